"""The training run's folder (thesis §2.2.1's logs and checkpoints): ``run.json`` (settings,
provenance per segment, status), the CSV log, orbax checkpoints at the curriculum boundaries and
the end, the checks a resume needs (the same task, the same network shapes) and the walking-bar
check that ends a run at its first pass (``--bar-every``).

:func:`husls_lib.train.train` drives these; they live here so the trainer reads top to bottom.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import time
from pathlib import Path

import jax
import numpy as np

from husls_lib import curriculum as CU
from husls_lib import paths as P
from husls_lib import reward as RW
from husls_lib import writes as W
from husls_lib.env import EnvConfig
from husls_lib.policy_files import (CKPT_DIR, LOG_NAME, META_NAME, NET_CONFIG, PATCH_DIR, checkpoint_digest,
                                    log_columns, relative_commit_marker, truncate_log)
from husls_lib.provenance import git_revision, git_state, machine

LOG_COLUMNS = log_columns()
TERMS = RW.TERMS


def check_observation_size(ckpt: Path, observation_size: int, out, variant: str) -> None:
    """``ValueError`` if checkpoint ``ckpt`` takes another observation size than the env's."""
    ck_obs = json.loads((ckpt / NET_CONFIG).read_text())["observation_size"]
    if ck_obs != observation_size:
        raise ValueError(f"--resume: the checkpoint in {out} takes {ck_obs} observations, the "
                         f"{variant!r} env gives {observation_size}")


def prepare_out(out, resume: bool, overwrite: bool) -> Path:
    """The run folder as an absolute path (orbax needs one), created: a folder that holds a run
    needs ``resume`` (continue it) or ``overwrite`` (its checkpoints, log and run.json removed)."""
    out = Path(out).resolve()
    if resume and overwrite:
        raise ValueError("resume and overwrite exclude each other")
    holds_run = (out / META_NAME).exists() or (out / CKPT_DIR).exists() or (out / LOG_NAME).exists()
    if holds_run and not resume:
        if not overwrite:
            raise ValueError(f"{out} already holds a training run: pass resume=True (--resume) to continue "
                             "it or overwrite=True (--overwrite) to replace it")
        import shutil
        shutil.rmtree(out / CKPT_DIR, ignore_errors=True)
        for name in (META_NAME, LOG_NAME):
            (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    return out


def check_resume(old_meta: dict, out, variant: str, env_cfg: EnvConfig, cfg: TrainConfig, layers) -> tuple:
    """(train config, env config) to resume a run with ``old_meta``: ``ValueError`` if the task
    or the network shapes differ; the run's own layers (when ``layers`` is None) and schedule."""
    if old_meta["variant"] != variant:
        raise ValueError(f"--resume with variant={variant!r}, but {out} was trained with {old_meta['variant']!r}")
    task_now, defaults = _as_json(env_cfg), _as_json(EnvConfig(variant=variant))  # defaults: older runs
    for key in TASK_FIELDS:
        was, new = old_meta["env_config"].get(key, defaults[key]), task_now[key]
        if isinstance(was, dict) and key in NESTED_DEFAULTS:
            was = {**json.loads(json.dumps(dataclasses.asdict(NESTED_DEFAULTS[key]))), **was}
            if key == "push" and was.get("directions") == "lateral":  # run.json before 2026-12-24
                was["directions"] = list(CU.SIDEWAYS)
        if was != new:
            if isinstance(was, dict) and isinstance(new, dict):  # name the fields that differ
                diff = sorted(k for k in new if was.get(k) != new.get(k))
                raise ValueError("--resume with " + ", ".join(f"{k}={new[k]!r}" for k in diff)
                                 + f", but {out} was trained with " + ", ".join(f"{k}={was.get(k)!r}" for k in diff))
            raise ValueError(f"--resume with {key}={new!r}, but {out} was trained with {was!r}")
    was_layers = {k: tuple(old_meta["train_config"][k]) for k in ("policy_layers", "value_layers")}
    if layers is None:  # the checkpoint's shapes, whatever the preset says today
        cfg = dataclasses.replace(cfg, **was_layers)
    for key, was in was_layers.items():
        if was != tuple(getattr(cfg, key)):
            raise ValueError(f"--resume with {key}={getattr(cfg, key)!r}, but {out} was trained with {was!r}")
    old_cur = old_meta["env_config"].get("curriculum")
    if env_cfg.curriculum is not None and old_cur:
        new_cur = _as_json(env_cfg)["curriculum"]
        older = {"pose_weights": [], "heavy_share": 0.0}  # what run.json files before a key was added trained with
        for key in ("stage_masses", "stage_poses", "pose_weights", "heavy_share"):
            was = old_cur.get(key, older.get(key, new_cur[key]))  # (masses, poses: the defaults)
            if was != new_cur[key]:
                raise ValueError(f"--resume with curriculum {key}={new_cur[key]!r}, but {out} was trained "
                                 f"with {was!r} (check --curriculum-stage, --pose-weights, --heavy-share)")
        # keep the run's schedule; steps beyond it train on in the last stage
        env_cfg = dataclasses.replace(env_cfg, curriculum=dataclasses.replace(
            env_cfg.curriculum, total_steps=old_cur["total_steps"]))
    return cfg, env_cfg


class RunMeta:
    """``run.json``: written at the start (status "running"), at every checkpoint and at the
    end, so an interrupted run still says what it is; a resumed run appends a segment."""

    def __init__(self, out, t0, old_meta: dict, run: RunConfig, cfg: TrainConfig, env_cfg: EnvConfig,
                 boundaries, start_step: int):
        self.path, self.t0 = Path(out) / META_NAME, t0
        init_from = P.repo_relative(run.init_from) if run.init_from is not None else None
        state = git_state()
        self.segment = {"from_step": start_step, "to_step": start_step, "wall_time_s": 0.0,
                        "git_revision": git_revision(), "git_commit": state["commit"],
                        "git_dirty": state["dirty"], "git_diff_sha256": state["diff_sha256"],
                        "git_diff": None, "machine": machine(),
                        "jax_devices": [str(d) for d in jax.devices()], "backend": cfg.backend}
        self.data = {"preset": run.preset, "variant": run.variant, "seed": run.seed, "status": "running",
                     "run_config": run.as_json(),
                     "train_config": dataclasses.asdict(cfg), "env_config": _as_json(env_cfg),
                     "init_from": init_from or old_meta.get("init_from"),
                     "checkpoint_sha256": old_meta.get("checkpoint_sha256", {}),
                     "curriculum_boundaries": [int(b) for b in boundaries], "resumed_from": start_step,
                     "final_step": start_step, "checkpoints": list(old_meta.get("checkpoints", [])),
                     "wall_time_s": 0.0,
                     "time_to_first_update_s": None, "git_revision": self.segment["git_revision"],
                     "machine": self.segment["machine"], "jax_devices": self.segment["jax_devices"],
                     "segments": old_meta.get("segments", []) + [self.segment], "command": run.command(),
                     "bar_checks": list(old_meta.get("bar_checks", [])),
                     "bar_met_at_step": old_meta.get("bar_met_at_step"),
                     "wall_time_to_bar_s": old_meta.get("wall_time_to_bar_s")}
        if state["dirty"]:  # the exact code of this segment: its commit + this patch
            patch = Path(out) / PATCH_DIR / f"segment_{len(self.data['segments']) - 1}_{start_step}.patch"
            W.write_text(patch, state["patch"])
            self.segment["git_diff"] = patch.relative_to(Path(out)).as_posix()  # relative to the run folder
        self.write(start_step, "running", None)

    def write(self, final_step: int, status: str, first_update_s, checkpoints=None) -> None:
        now = round(time.time() - self.t0, 1)
        self.segment.update(to_step=int(final_step), wall_time_s=now)
        d = self.data
        d.update(status=status, final_step=int(final_step), wall_time_s=now,
                 total_wall_time_s=round(sum(s["wall_time_s"] for s in d["segments"]), 1))
        if first_update_s is not None:
            d["time_to_first_update_s"] = first_update_s
        if checkpoints is not None:
            d["checkpoints"] = checkpoints
        W.write_text(self.path, json.dumps(d, indent=1, default=str, allow_nan=False))


class RunLog:
    """brax's ``progress_fn``: one CSV row per PPO update (:data:`LOG_COLUMNS`), a progress bar,
    and optionally the same scalars in TensorBoard (``<out>/tensorboard``, tensorboardX)."""

    def __init__(self, out, t0, start_step: int, total: int, curriculum, resume: bool, progress: bool,
                 tensorboard: bool, desc: str):
        out = Path(out)
        path = out / LOG_NAME
        if resume and path.exists():
            truncate_log(path, start_step)  # rows past the checkpoint are trained again
        new = not (resume and path.exists())
        self._file = path.open("w" if new else "a", newline="")
        self._csv = csv.DictWriter(self._file, fieldnames=LOG_COLUMNS)
        if new:
            self._csv.writeheader()
        self.t0, self.start, self.total, self.curriculum = t0, start_step, total, curriculum
        self.last_step, self.last_time, self.first_update_s = start_step, t0, None
        self.bar = None
        if progress:
            from tqdm.auto import tqdm
            self.bar = tqdm(total=total, initial=start_step, unit="step", desc=desc)
        self.tb = None
        if tensorboard:
            from tensorboardX import SummaryWriter
            self.tb = SummaryWriter(str(out / "tensorboard"))

    def __call__(self, step: int, metrics: dict) -> None:
        if "episode/sum_reward" not in metrics:
            return
        g, now = self.start + int(step), time.time()
        if self.first_update_s is None:
            self.first_update_s = now - self.t0
        sps = (g - self.last_step) / max(now - self.last_time, 1e-9)
        self.last_step, self.last_time = g, now
        length = float(metrics["episode/length"])
        row = {"env_steps": g, "wall_time_s": round(now - self.t0, 2), "steps_per_s": round(sps, 1),
               "mean_episode_return": float(metrics["episode/sum_reward"]), "mean_episode_length": length,
               "curriculum_stage": int(CU.stage_of(self.curriculum, g)) + 1 if self.curriculum else 1,
               "mean_sl_mass_kg": float(metrics.get("episode/sl_mass", 0.0)) / max(length, 1.0)}
        for t in TERMS:  # per-step mean of each weighted term
            row[f"term_{t}"] = float(metrics.get(f"episode/{t}", np.nan)) / max(length, 1.0)
        # fraction of finished episodes that ended on a non-finite physics state
        row["nonfinite_episodes"] = float(metrics.get("episode/nonfinite", np.nan))
        self._csv.writerow(row)
        self._file.flush()
        if self.tb is not None:
            for k, v in row.items():
                if k != "env_steps":
                    group = "terms" if k.startswith("term_") else "curriculum" if k in (
                        "curriculum_stage", "mean_sl_mass_kg") else "train"
                    self.tb.add_scalar(f"{group}/{k}", v, g)
            self.tb.flush()
        if self.bar is not None:
            self.bar.n = min(g, self.total)
            self.bar.set_postfix(ret=f"{row['mean_episode_return']:.1f}", len=f"{length:.0f}", sps=f"{sps:.0f}",
                                 stage=row["curriculum_stage"])
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.tb is not None:
            self.tb.close()
        self._file.close()


class Checkpointer:
    """brax's ``policy_params_fn``: an orbax checkpoint (+ its sha256 in ``run.json``) at every
    evaluation point; a rolling "latest" one (for ``--resume``) replaces the previous one unless
    that marked a curriculum boundary; the last one stays."""

    def __init__(self, out, net_config, boundaries, start_step: int, meta: RunMeta, after_save=None):
        self.dir, self.net_config, self.boundaries, self.meta = Path(out) / CKPT_DIR, net_config, boundaries, meta
        self.prev, self.saved = start_step, []   # saved: [(step, keep)] of this segment
        self.earlier = [s for s in meta.data["checkpoints"] if s <= start_step]  # earlier segments' (kept)
        self.after_save, self.params = after_save, None  # after_save(step): e.g. a BarCheck

    def __call__(self, step: int, make_policy, params) -> None:
        g = self.meta.data["resumed_from"] + int(step)
        self.params = params
        if step > 0:
            self.save(g, params, keep=any(self.prev < b <= g for b in self.boundaries))
        self.prev = g
        if step > 0 and self.after_save is not None:
            self.after_save(g)  # may raise BarMet, which ends ppo.train with this checkpoint the last

    def save(self, step: int, params, keep: bool) -> None:
        from brax.training.agents.ppo import checkpoint as ppo_checkpoint

        ppo_checkpoint.save(self.dir, step, params, self.net_config)
        ckpt = self.dir / f"{step:012d}"
        relative_commit_marker(ckpt)
        digests = self.meta.data["checkpoint_sha256"]
        digests[str(step)] = checkpoint_digest(ckpt)
        if self.saved and not self.saved[-1][1]:
            import shutil
            shutil.rmtree(self.dir / f"{self.saved[-1][0]:012d}", ignore_errors=True)
            digests.pop(str(self.saved[-1][0]), None)
            self.saved.pop()
        self.saved.append((step, keep))
        self.meta.write(step, "running", None, self.earlier + [s for s, _ in self.saved])

    def final(self, params) -> None:
        """The end of the run is always a checkpoint."""
        if not self.saved or self.saved[-1][0] != self.prev:
            self.save(self.prev, params, keep=True)


class BarMet(Exception):
    """Raised by :class:`BarCheck` at the first pass of the walking bar: ends ``ppo.train``."""


class BarCheck:
    """The walking bar during training (``--bar-every``): from env step ``after`` (the last
    curriculum boundary; 0 without a curriculum) on, at the first checkpoint every ``every`` env
    steps, ``check(out, eval_cfg, progress=, conditions=)`` (the trainer passes
    :func:`husls_lib.evaluate.check_bar`: this module knows nothing of evaluation) on the run
    folder's newest checkpoint. Each check is a row of ``run.json``'s ``bar_checks`` (step, wall time, failing
    conditions and their failed criteria, survival per condition); at the first pass ``bar_met_at_step`` and
    ``wall_time_to_bar_s`` (all segments, checks included) are recorded and :class:`BarMet` is raised."""

    def __init__(self, out, every: int, after: int, eval_cfg, meta: RunMeta, check, progress: bool = True,
                 conditions=None):
        self.out, self.every, self.after, self.eval_cfg, self.meta = Path(out), int(every), int(after), eval_cfg, meta
        self.check = check
        self.progress, self.conditions = progress, (None if conditions is None else list(conditions))
        done = [c["step"] for c in meta.data["bar_checks"]]
        self.last = max(done) if done else None

    def due(self, step: int) -> bool:
        return step >= self.after and (self.last is None or step - self.last >= self.every)

    def __call__(self, step: int) -> None:
        if not self.due(step):
            return
        result = self.check(self.out, self.eval_cfg, progress=self.progress, conditions=self.conditions)
        d, n = self.meta.data, self.eval_cfg.episodes
        more = {r["condition"]: r["episodes"] for r in result["rows"] if r.get("episodes", n) != n}
        wall = round(sum(s["wall_time_s"] for s in d["segments"][:-1]) + time.time() - self.meta.t0, 1)
        d["bar_checks"].append({"step": int(step), "wall_time_s": wall, "meets_bar": result["meets_bar"],
                                "failing": result["failing"], "episodes": self.eval_cfg.episodes,
                                "conditions": [r["condition"] for r in result["rows"]],
                                "completed": {r["condition"]: r["completed"] for r in result["rows"]},
                                **({"episodes_by_condition": more} if more else {}),
                                "failed_criteria": {r["condition"]: [k for k, ok in r.get("pass", {}).items() if not ok]
                                                    for r in result["rows"] if not r["meets_bar"]}})
        self.last = step
        if result["meets_bar"]:
            d.update(bar_met_at_step=int(step), wall_time_to_bar_s=wall)
        self.meta.write(step, "running", None)
        if self.progress:
            print(f"bar check at {step} steps: " + ("passed" if result["meets_bar"] else
                                                    f"failing {', '.join(result['failing'])}"), flush=True)
        if result["meets_bar"]:
            raise BarMet(step)


TASK_FIELDS = ("max_root_deviation", "max_site_deviation", "arm_motion", "push", "reward", "episode_length",
               "action_scale", "fall_height", "fall_tilt")  # must match on --resume
NESTED_DEFAULTS = {"reward": RW.RewardConfig(), "arm_motion": CU.ArmMotionConfig(),
                   "push": CU.PushRandomization()}  # fields older run.json files lack take these


def _as_json(env_cfg: EnvConfig) -> dict:
    """``env_cfg`` as plain JSON values (nested configs as dicts, tuples as lists)."""
    return json.loads(json.dumps(dataclasses.asdict(env_cfg)))
