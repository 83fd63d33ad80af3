"""husls_lib.train: smoke preset end to end, logs, checkpoints, resume, load_policy."""
import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from husls_lib import train as T

from husls_lib import policy_files as PF


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke")
    meta = T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), seed=0), progress=False)
    return out, meta


def test_smoke_training_runs_end_to_end(smoke_run):
    out, meta = smoke_run
    assert meta["final_step"] >= T.PRESETS["smoke"].num_timesteps
    log = PF.read_log(out)
    assert len(log["env_steps"]) >= 3 and np.all(np.diff(log["env_steps"]) > 0)
    assert np.isfinite(log["mean_episode_return"]).all()
    assert (log["mean_episode_length"] > 0).all()
    assert set(log["curriculum_stage"]) <= {1, 2, 3, 4, 5} and log["curriculum_stage"][-1] == 5
    assert log["term_survival"].max() <= 5.0 and log["term_fall"].min() >= -4.0
    assert np.isfinite(log["term_site_pos"]).all()  # no NaN leaks from a bad physics state
    assert ((log["nonfinite_episodes"] >= 0) & (log["nonfinite_episodes"] <= 1)).all()
    saved = json.loads((out / PF.META_NAME).read_text())
    assert saved["checkpoints"][-1] == saved["final_step"] and "git_revision" in saved


def test_checkpoint_load_gives_identical_actions(smoke_run):
    from brax.training.agents.ppo import networks as ppo_networks
    from brax.training.acme import running_statistics

    out, meta = smoke_run
    policy = jax.jit(PF.load_policy(out))
    cfg = T.PRESETS["smoke"]
    net = T.network_factory(cfg)(88, 11, preprocess_observations_fn=running_statistics.normalize)
    direct = ppo_networks.make_inference_fn(net)(meta["params"], deterministic=True)
    obs = jax.random.normal(jax.random.PRNGKey(0), (5, 88))
    a = policy(obs)
    # float32; jit vs eager fusion differs in the last digits
    np.testing.assert_allclose(np.asarray(a), np.asarray(direct(obs, jax.random.PRNGKey(1))[0]),
                               atol=2e-5)
    assert a.shape == (5, 11) and float(jnp.abs(a).max()) <= 1.0


def test_training_is_deterministic_for_a_seed(smoke_run, tmp_path, monkeypatch):
    out, meta = smoke_run
    monkeypatch.chdir(tmp_path)  # a relative run folder, as from the CLI
    again = T.train(T.RunConfig(preset="smoke", variant="sl", out=str("again"), seed=0), progress=False)
    tmp_path = tmp_path / "again"
    first, second = PF.read_log(out), PF.read_log(tmp_path)
    keep = first["env_steps"] <= meta["final_step"]  # the resume test may append rows later
    for col in ("env_steps", "mean_episode_return", "mean_episode_length", "term_site_pos"):
        np.testing.assert_array_equal(first[col][keep], second[col])
    obs = jax.random.normal(jax.random.PRNGKey(2), (3, 88))
    np.testing.assert_array_equal(np.asarray(PF.load_policy(out)(obs)),
                                  np.asarray(PF.load_policy(tmp_path)(obs)))
    assert again["final_step"] == meta["final_step"]


def test_resume_continues_the_run(smoke_run):
    out, meta = smoke_run
    # the preset's nets changed since the run started: resume keeps the run's own
    changed = dataclasses.replace(T.PRESETS["smoke"], policy_layers=(8,), value_layers=(8,))
    more = T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), resume=True, train_config=changed,
                               steps=meta["final_step"] + 4096), progress=False)
    assert more["resumed_from"] == meta["final_step"] and more["final_step"] > meta["final_step"]
    log = PF.read_log(out)
    assert log["env_steps"].max() > meta["final_step"]  # appended, not restarted
    assert np.all(np.diff(log["env_steps"]) > 0)
    saved = json.loads((out / PF.META_NAME).read_text())
    assert [s["from_step"] for s in saved["segments"]] == [0, meta["final_step"]]
    assert saved["status"] == "finished" and saved["total_wall_time_s"] >= saved["wall_time_s"]
    assert saved["train_config"]["policy_layers"] == list(meta["train_config"]["policy_layers"]) == [64, 64]
    _, step = PF.latest_checkpoint(out)
    assert step == more["final_step"]
    # every segment's checkpoints stay listed (and loadable) after a resume
    assert set(meta["checkpoints"]) < set(saved["checkpoints"]) and saved["checkpoints"][-1] == step
    for s in saved["checkpoints"]:
        PF.listed_checkpoint(out / PF.CKPT_DIR / f"{s:012d}")


def test_ctrl_c_records_interrupted(tmp_path, monkeypatch):
    from brax.training.agents.ppo import train as ppo

    def interrupted(**kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(ppo, "train", interrupted)
    with pytest.raises(KeyboardInterrupt):
        T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "r")), progress=False)
    assert json.loads((tmp_path / "r" / PF.META_NAME).read_text())["status"] == "interrupted"


def test_sigterm_records_interrupted_and_exits_143(tmp_path, monkeypatch):
    """``kill PID`` (SIGTERM) on a training ends it as Ctrl-C does: run.json says "interrupted"."""
    import os
    import signal
    import sys
    import time

    from brax.training.agents.ppo import train as ppo

    def killed(**kw):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(30)  # the handler raises long before this ends
        raise AssertionError("SIGTERM did not stop the run")
    monkeypatch.setattr(ppo, "train", killed)
    monkeypatch.setattr(sys, "argv", ["train", "--preset", "smoke", "--variant", "baseline", "--out",
                                      str(tmp_path / "r")])
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as stop:
        T.main()
    assert stop.value.code == 143
    assert json.loads((tmp_path / "r" / PF.META_NAME).read_text())["status"] == "interrupted"
    assert signal.getsignal(signal.SIGTERM) is before  # run_main put the old handler back


def test_a_refused_warm_start_leaves_no_folder(tmp_path):
    with pytest.raises(ValueError, match="more than the env"):  # an sl policy cannot warm-start a baseline
        T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "new"),
                            init_from=str(PF.POLICIES_DIR / "curriculum")), progress=False)
    assert not (tmp_path / "new").exists()


def test_cli_refusals_are_one_line(smoke_run, tmp_path):
    import os
    import subprocess
    import sys

    run = _copy_of(smoke_run, tmp_path)
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / PF.META_NAME).write_text("")
    for args, says in ((["--preset", "smoke", "--out", str(run)], "already holds a training run"),
                       (["--preset", "smoke", "--out", str(tmp_path / "empty"), "--resume"], "not valid JSON"),
                       (["--preset", "smoke", "--variant", "baseline", "--out", str(tmp_path / "w"),
                         "--init-from", str(PF.POLICIES_DIR / "curriculum")], "more than the env"),
                       (["--preset", "smoke", "--out", str(tmp_path / "w"),
                         "--init-from", str(PF.POLICIES_DIR / "baseline")], "pass --layers 512 256 128"),
                       (["--preset", "smoke", "--out", str(tmp_path / "w"), "--pose-weights", "neutral=2"],
                        "need --curriculum-stage"),
                       (["--preset", "smoke", "--out", str(tmp_path / "w"), "--curriculum-stage", "5",
                         "--pose-weights", "neutral"], "must read NAME=WEIGHT"),
                       (["--preset", "smoke", "--out", str(tmp_path / "w"), "--arm-motion-share", "0.5"],
                        "no effect without arm_motion")):
        r = subprocess.run([sys.executable, "-m", "husls_lib.train", *args], capture_output=True, text=True,
                           timeout=300, env=dict(os.environ, HUSLS_FAST="1"))
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr[-1500:]
    assert not (tmp_path / "w").exists()


def test_resume_refuses_another_task(smoke_run):
    out, meta = smoke_run
    with pytest.raises(ValueError, match="w_root=1.0"):
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), resume=True, root_weight=1.0, steps=meta["final_step"] + 100_000), progress=False)
    with pytest.raises(ValueError, match=r"policy_layers=\(32,\)"):  # checkpoint shapes differ
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), resume=True, layers=(32,), steps=meta["final_step"] + 100_000), progress=False)
    with pytest.raises(ValueError, match="impulse_range"):  # pushes are part of the task
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), resume=True, push_impulse=50.0,
                            steps=meta["final_step"] + 100_000), progress=False)
    with pytest.raises(ValueError, match="stage_masses"):  # so is the curriculum's stage table
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(out), resume=True, curriculum_stage=5,
                            steps=meta["final_step"] + 100_000), progress=False)


def test_truncate_log_drops_rows_past_a_checkpoint(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("env_steps,mean_episode_return\n10,1\n20,2\n30,3\n")
    assert PF.truncate_log(path, 20) == 1
    assert path.read_text().splitlines() == ["env_steps,mean_episode_return", "10,1", "20,2"]


def test_missing_and_corrupt_checkpoints(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        PF.load_policy(tmp_path / "nope")
    with pytest.raises(FileNotFoundError, match="no complete checkpoint"):
        PF.load_policy(tmp_path)
    bad = tmp_path / "checkpoints" / "000000000100"
    bad.mkdir(parents=True)
    (bad / PF.NET_CONFIG).write_text("{not json")
    with pytest.raises(FileNotFoundError, match="incomplete"):  # no orbax metadata: skipped
        PF.load_policy(tmp_path)
    (bad / "_METADATA").write_text("{}")
    with pytest.raises(ValueError, match="not listed with a sha256"):  # no run.json lists it
        PF.load_policy(tmp_path)
    with pytest.raises(ValueError, match="unreadable or corrupt"):
        PF.load_policy(tmp_path, allow_unlisted=True)


def _copy_of(smoke_run, tmp_path):
    """A copy of the module's smoke run to spoil."""
    import shutil

    run = tmp_path / "run"
    shutil.copytree(smoke_run[0], run)
    return run


def test_interrupted_saves_and_tampered_checkpoints(smoke_run, tmp_path):
    import shutil

    out = smoke_run[0]
    run = _copy_of(smoke_run, tmp_path)
    ckpt, step = PF.latest_checkpoint(run)
    (run / "checkpoints" / f"{step + 512:012d}.orbax-checkpoint-tmp").mkdir()  # a kill during a save
    (run / "checkpoints" / f"{step + 1024:012d}").mkdir()                       # an empty newest folder
    assert PF.latest_checkpoint(run) == (ckpt, step)                             # falls back to the complete one
    assert str(step) in json.loads((run / PF.META_NAME).read_text())["checkpoint_sha256"]
    PF.load_policy(run)                                                         # verifies the digest
    cfg_file = ckpt / PF.NET_CONFIG
    cfg = json.loads(cfg_file.read_text())
    cfg["normalize_observations"] = not cfg["normalize_observations"]
    cfg_file.write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match="does not match the sha256"):
        PF.load_policy(run)
    shutil.rmtree(run / "checkpoints")
    shutil.copytree(out / "checkpoints", run / "checkpoints")
    data = sorted((ckpt / "d").rglob("*")) if (ckpt / "d").exists() else []
    blob = next(p for p in data if p.is_file())
    raw = bytearray(blob.read_bytes())
    raw[len(raw) // 2] ^= 1                                                    # one flipped bit
    blob.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="sha256"):
        PF.load_policy(run)


def test_training_into_a_finished_run_needs_resume_or_overwrite(smoke_run, tmp_path):
    run = _copy_of(smoke_run, tmp_path)
    with pytest.raises(ValueError, match="already holds a training run"):
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(run)), progress=False)
    with pytest.raises(ValueError, match="exclude each other"):
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(run), resume=True, overwrite=True), progress=False)
    (run / PF.META_NAME).unlink()
    with pytest.raises(FileNotFoundError, match="run.json is missing"):
        T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(run), resume=True, steps=20_000), progress=False)
    assert not (run / PF.META_NAME).exists()  # nothing rewritten before the refusal


def test_presets():
    assert T.PRESETS["paper"].num_timesteps == 500_000_000
    assert T.PRESETS["paper"].policy_layers == (1024, 512, 256)
    assert all(p.discounting == 0.99 for p in T.PRESETS.values())
    with pytest.raises(ValueError, match="unknown preset 'huge'"):
        T.preset("huge")
    with pytest.raises(ValueError, match="num_timesteps -5"):
        T.preset("smoke", -5)
    small = T.preset("cpu", layers=(32, 16), epochs=2)
    assert small.policy_layers == small.value_layers == (32, 16) and small.num_updates_per_batch == 2
    assert small.num_envs == T.PRESETS["cpu"].num_envs  # nothing else changes
    with pytest.raises(ValueError, match=r"layers \(0,\)"):
        T.preset("cpu", layers=(0,))
    with pytest.raises(ValueError, match="epochs 0"):
        T.preset("cpu", epochs=0)


def test_jit_init_builds_the_same_networks():
    factory = T.network_factory(T.PRESETS["smoke"])
    plain, fast = factory(10, 3), T.jit_init(factory)(10, 3)
    key = jax.random.PRNGKey(3)
    for name in ("policy_network", "value_network"):
        a, b = getattr(plain, name).init(key), getattr(fast, name).init(key)
        assert jax.tree.structure(a) == jax.tree.structure(b)
        for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
            np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-6, atol=1e-7)


def test_no_eval_env_is_a_trivial_stand_in():
    env = T.NoEvalEnv(59, 11)
    state = env.reset(jax.random.PRNGKey(0))
    assert state.obs.shape == (59,) and env.action_size == 11
    with pytest.raises(NotImplementedError, match="husls_lib.evaluate"):
        env.step(state, jax.numpy.zeros(11))


def test_ppo_settings_carry_the_preset():
    cfg = T.preset("cpu", epochs=2)
    kw = T.ppo_settings(cfg)
    assert kw["num_updates_per_batch"] == 2 and kw["num_envs"] == 512 and kw["unroll_length"] == 20
    assert kw["discounting"] == 0.99 and kw["normalize_observations"] is True
    assert callable(kw["network_factory"])


def test_warm_start_from_a_baseline_policy_acts_like_it(tmp_path):
    """A baseline (59-input) policy widened to the sl observation (88) gives the same actions
    on observations whose first 59 entries are the baseline's, whatever the SL block holds."""
    from brax.training.acme import running_statistics
    from brax.training.agents.ppo import networks as ppo_networks

    T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "b")), progress=False)
    base = PF.load_policy(tmp_path / "b")
    norm, pol, val = PF.warm_start_params(tmp_path / "b", 88)
    assert norm.mean.shape == (88,) and pol["params"]["hidden_0"]["kernel"].shape[0] == 88
    net = ppo_networks.make_ppo_networks(88, 11, preprocess_observations_fn=running_statistics.normalize,
                                         policy_hidden_layer_sizes=(64, 64), value_hidden_layer_sizes=(64, 64),
                                         activation=jax.nn.tanh)
    wide = ppo_networks.make_inference_fn(net)((norm, pol), deterministic=True)
    obs = jax.random.normal(jax.random.PRNGKey(0), (16, 88))
    np.testing.assert_allclose(np.asarray(wide(obs, jax.random.PRNGKey(0))[0]),
                               np.asarray(base(obs[:, :59])), atol=1e-5)
    with pytest.raises(ValueError, match="more than the env's 40"):
        PF.warm_start_params(tmp_path / "b", 40)
    meta = T.train(T.RunConfig(preset="smoke", variant="sl", out=str(tmp_path / "s"), init_from=tmp_path / "b", max_site_deviation=0.15, layers=(64, 64)), progress=False)
    assert meta["init_from"] == str(tmp_path / "b") and meta["env_config"]["max_site_deviation"] == 0.15
    with pytest.raises(ValueError, match="max_site_deviation"):
        T.train(T.RunConfig(preset="smoke", variant="sl", out=str(tmp_path / "s"), resume=True, steps=20_000), progress=False)


def _tb_tags(folder):
    """Scalar tags in a TensorBoard event folder (TFRecord framing parsed by hand)."""
    import struct

    from tensorboardX.proto import event_pb2

    tags = set()
    for f in folder.glob("events.out.tfevents.*"):
        raw = f.read_bytes()
        i = 0
        while i < len(raw):
            (n,) = struct.unpack("<Q", raw[i:i + 8])
            ev = event_pb2.Event.FromString(raw[i + 12:i + 12 + n])
            tags |= {v.tag for v in ev.summary.value}
            i += 12 + n + 4
    return tags


def test_tensorboard_gets_the_csv_scalars(tmp_path):
    meta = T.train(T.RunConfig(preset="smoke", variant="sl", out=str(tmp_path), tensorboard=True), progress=False)
    tags = _tb_tags(tmp_path / "tensorboard")
    assert {"train/mean_episode_return", "curriculum/curriculum_stage", "terms/term_site_pos"} <= tags
    assert len(tags) == len(T.LOG_COLUMNS) - 1  # every CSV column but the step
    assert "--tensorboard" in meta["command"]
    assert T.RunConfig(out="runs/x", layers=(512, 256), root_weight=0.0, resume=True).command() == \
        "python -m husls_lib.train --out runs/x --preset cpu --variant sl --layers 512 256 --resume"


def test_the_cli_is_derived_from_the_run_config():
    """Every CLI field of RunConfig is an option with its default; parsing gives the config back."""
    import argparse

    parser = argparse.ArgumentParser()
    T.add_run_arguments(parser)
    args = parser.parse_args(["--out", "runs/x", "--layers", "32", "16", "--arm-motion", "0.3", "--resume"])
    run = T.run_from_args(args)
    assert run == T.RunConfig(out="runs/x", layers=(32, 16), arm_motion=0.3, resume=True)
    assert run.arm_motion_config().max_amplitude == 0.3 and run.training().policy_layers == (32, 16)
    # the generated command line parses back to the same run
    again = T.run_from_args(parser.parse_args(run.command().split()[3:]))
    assert again == run
    cli = {f.name for f in dataclasses.fields(T.RunConfig) if f.metadata["cli"]}
    assert cli == {a.dest for a in parser._actions} - {"help"}
    with pytest.raises(ValueError, match="root_weight nan"):
        T.RunConfig(out="runs/x", root_weight=float("nan")).validated()
    with pytest.raises(ValueError, match="max_root_deviation 0"):
        T.RunConfig(out="runs/x", max_root_deviation=0.0).validated()
    # the envelope options: arm corner, pushes, one held curriculum stage
    run = T.RunConfig(out="runs/x", arm_motion=0.5, arm_corner=0.3, arm_motion_from_stage=1, push_impulse=80.0,
                      curriculum_stage=5).validated()
    env = run.env(run.training())
    assert env.arm_motion.corner_share == 0.3 and env.push.impulse_range == (0.0, 80.0)
    assert env.curriculum.n_stages == 1 and env.curriculum.stage_masses == ((19.0, 30.0),)
    assert T.run_from_args(parser.parse_args(run.command().split()[3:])) == run
    for bad, says in ((dict(arm_corner=0.3), "arm_corner"), (dict(push_impulse=-1.0), "push_impulse"),
                      (dict(curriculum_stage=9), "curriculum stage 9"),
                      (dict(curriculum_stage=5, arm_motion=0.3), "arm_motion_from_stage 3")):
        with pytest.raises(ValueError, match=says):
            T.RunConfig(out="runs/x", **bad).validated()


def test_git_state_sees_a_dirty_tree_and_its_untracked_files(tmp_path):
    import subprocess

    from husls_lib import provenance as PV

    def git(*a):
        subprocess.run(["git", *a], cwd=tmp_path, check=True, capture_output=True)
    git("init", "-q")
    (tmp_path / "a.py").write_text("x = 1\n")
    git("add", "a.py")
    git("-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "a")
    clean = PV.git_state(tmp_path)
    assert clean["dirty"] is False and clean["diff_sha256"] is None and len(clean["commit"]) == 40
    (tmp_path / "a.py").write_text("x = 2\n")
    (tmp_path / "new.py").write_text("y = 3\n")
    dirty = PV.git_state(tmp_path)
    assert dirty["dirty"] and "+x = 2" in dirty["patch"] and "+y = 3" in dirty["patch"]
    assert dirty["commit"] == clean["commit"] and len(dirty["diff_sha256"]) == 64


def test_a_dirty_tree_is_recorded_with_its_patch(tmp_path, monkeypatch):
    import hashlib

    from brax.training.agents.ppo import train as ppo

    from husls_lib import provenance as PV
    from husls_lib import run_folder as RF

    patch = "diff --git a/x b/x\n+changed\n"
    monkeypatch.setattr(RF, "git_state", lambda: {"commit": "c" * 40, "dirty": True, "patch": patch,
                                                 "diff_sha256": hashlib.sha256(patch.encode()).hexdigest()})

    def stop(**kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(ppo, "train", stop)
    with pytest.raises(KeyboardInterrupt):
        T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "r")), progress=False)
    seg = json.loads((tmp_path / "r" / PF.META_NAME).read_text())["segments"][-1]
    assert seg["git_dirty"] is True and seg["git_commit"] == "c" * 40
    saved = (tmp_path / "r" / seg["git_diff"]).read_text()
    assert saved == patch and hashlib.sha256(saved.encode()).hexdigest() == seg["git_diff_sha256"]
    assert PV.git_state()["commit"] != "unknown"  # this checkout is a git tree


def test_training_stops_at_the_first_bar_pass(tmp_path, monkeypatch):
    """--bar-every: checks come at most bar_every steps apart, each is a row of run.json, and the
    run ends at the first pass with that checkpoint its last (check_bar faked: fails, then passes)."""
    from husls_lib import evaluate as EV

    calls = []

    def fake_check(policy_dir, cfg, progress=False, conditions=None):
        calls.append((Path(policy_dir), cfg.episodes))
        ok = len(calls) >= 2
        return {"meets_bar": ok, "failing": [] if ok else ["baseline"],
                "rows": [{"condition": "baseline", "completed": cfg.episodes if ok else 0, "meets_bar": ok,
                          "pass": {"survival": ok, "grf": True}}]}

    monkeypatch.setattr(EV, "check_bar", fake_check)
    run = T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "r"), steps=16_384,
                      bar_every=2_048, bar_episodes=3)
    assert run.evals(run.training(), 0) == 9  # 16384 / 2048 callbacks after the first
    meta = T.train(run, progress=False)
    assert len(calls) == 2 and calls[0] == (tmp_path / "r", 3)
    assert run.bar_config().seed == T.BAR_CHECK_SEED >= 100  # not the final bar's episode seeds
    saved = json.loads((tmp_path / "r" / "run.json").read_text())
    assert saved["status"] == "finished" and [c["meets_bar"] for c in saved["bar_checks"]] == [False, True]
    assert saved["bar_met_at_step"] == saved["bar_checks"][1]["step"] == saved["final_step"] < 16_384
    assert saved["checkpoints"][-1] == saved["final_step"] and saved["wall_time_to_bar_s"] > 0
    assert saved["bar_checks"][0]["failing"] == ["baseline"] and meta["params"] is not None
    assert saved["bar_checks"][0]["failed_criteria"] == {"baseline": ["survival"]}
    assert saved["bar_checks"][1]["failed_criteria"] == {}
    PF.load_policy(tmp_path / "r")  # the bar's checkpoint loads


def test_bar_conditions_pick_the_checked_conditions(tmp_path, monkeypatch):
    """--bar-conditions: the checks run only those (named in each run.json row); bad names refused."""
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB

    seen = []

    def fake_check(policy_dir, cfg, progress=False, conditions=None):
        seen.append(conditions)
        return {"meets_bar": True, "failing": [], "rows": [{"condition": c, "completed": cfg.episodes,
                                                             "meets_bar": True, "pass": {}} for c in conditions]}

    monkeypatch.setattr(EV, "check_bar", fake_check)
    run = T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "r"), steps=8_192,
                      bar_every=2_048, bar_episodes=2, bar_conditions=("baseline",)).validated()
    T.train(run, progress=False)
    saved = json.loads((tmp_path / "r" / "run.json").read_text())
    assert seen == [["baseline"]] and saved["bar_checks"][0]["conditions"] == ["baseline"]
    assert WB.bar_condition_names("sl", ("neutral", "static_reach")) == ["neutral", "static_reach"]
    for kw, says in ((dict(bar_conditions=("neutral",)), "not conditions of a baseline policy"),
                     (dict(bar_conditions=("baseline",), bar_every=None), "no effect without bar_every")):
        with pytest.raises(ValueError, match=says):
            T.RunConfig(**{**dict(preset="smoke", variant="baseline", out=str(tmp_path / "q"), bar_every=2_048),
                           **kw}).validated()


def test_check_bar_reports_the_failing_conditions():
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB

    res = EV.check_bar("data/policies/baseline", WB.EvalConfig(episodes=2, duration=0.5, cross_physics=()))
    assert [r["condition"] for r in res["rows"]] == ["baseline"]
    assert res["meets_bar"] == (not res["failing"]) and set(res["failing"]) <= {"baseline"}
    more = EV.check_bar("data/policies/baseline", WB.EvalConfig(episodes=2, duration=0.5, cross_physics=()),
                        episodes={"baseline": 3})
    assert [r["episodes"] for r in res["rows"] + more["rows"]] == [2, 3]
    with pytest.raises(ValueError, match="bar_every"):
        T.RunConfig(out="runs/x", bar_every=0).validated()


def test_seed_runs_fill_each_seeds_own_warm_start(tmp_path):
    """``--init-from .../baseline_s{seed}``: seed s warm-starts from its own policy; a missing one
    is refused by name, and the placeholder is refused outside --seeds."""
    (tmp_path / "base_s1").mkdir()
    (tmp_path / "base_s2").mkdir()
    run = T.RunConfig(preset="smoke", variant="sl", out=str(tmp_path / "cur"),
                      init_from=str(tmp_path / "base_s{seed}")).validated()
    assert [r.init_from for r in T.seed_runs(run, (1, 2))] == [str(tmp_path / "base_s1"), str(tmp_path / "base_s2")]
    with pytest.raises(FileNotFoundError, match="base_s3"):
        T.seed_runs(run, (3,))
    with pytest.raises(ValueError, match="names {seed}"):
        T.train(run, progress=False)
    assert not (tmp_path / "cur").exists()


def test_bar_more_episodes_give_a_condition_more_episodes_in_the_checks(tmp_path, monkeypatch):
    """--bar-more-episodes: that condition's check runs N episodes (a row of run.json says so), the
    others bar_episodes; malformed items, counts < 1 and conditions the variant lacks are refused."""
    from husls_lib import evaluate as EV

    seen = []

    def fake_check(policy_dir, cfg, progress=False, conditions=None, episodes=None):
        seen.append(dict(episodes))
        rows = [{"condition": c, "episodes": episodes.get(c, cfg.episodes), "completed": episodes.get(c, cfg.episodes),
                 "meets_bar": True, "pass": {}} for c in ("baseline",)]
        return {"meets_bar": True, "failing": [], "rows": rows}

    monkeypatch.setattr(EV, "check_bar", fake_check)
    run = T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "r"), steps=8_192, bar_every=2_048,
                      bar_episodes=2, bar_more_episodes=("baseline=5",)).validated()
    T.train(run, progress=False)
    row = json.loads((tmp_path / "r" / "run.json").read_text())["bar_checks"][0]
    assert seen == [{"baseline": 5}] and row["episodes"] == 2 and row["episodes_by_condition"] == {"baseline": 5}
    assert T.RunConfig(out="x", recipe="envelope").bar_more_episodes == ("push_lateral=90",)
    assert T.parse_bar_more_episodes(("push_lateral=90", "neutral=40")) == {"push_lateral": 90, "neutral": 40}
    for items, says in ((("push_lateral",), "must read NAME=EPISODES"), (("push_lateral=0",), "integer >= 1"),
                        (("push_lateral=2.5",), "integer >= 1"), (("flying=9",), "not conditions of a sl policy")):
        with pytest.raises(ValueError, match=says):
            T.parse_bar_more_episodes(items)
    with pytest.raises(ValueError, match="have no effect without bar_every"):
        T.RunConfig(out=str(tmp_path / "q"), bar_more_episodes=("push_lateral=90",)).validated()


def test_a_recipe_fills_the_options_left_at_their_default_and_its_line_repeats_it(tmp_path):
    import argparse

    parser = argparse.ArgumentParser()
    T.add_run_arguments(parser)
    line = f"--out {tmp_path / 'r'} --recipe envelope --init-from data/policies/curriculum --steps 9000000"
    run = T.run_from_args(parser.parse_args(line.split()))
    assert run.steps == 9_000_000 and run.arm_reach == 0.3 and run.feasible_arms and run.curriculum_stage == 5
    assert run.arm_motion_config().reach_share == 0.3 and run.curriculum(100).heavy_share == 0.4
    assert run.arm_motion_config().freq_range == (0.2, 1.0)  # the bar's slow full-amplitude sweeps included
    again = T.run_from_args(parser.parse_args(run.command().split()[3:]))
    assert again == run
    assert T.RunConfig(out="x", recipe="curriculum").bar_conditions == T.WALKING_CONDITIONS
    with pytest.raises(ValueError, match="arm_reach"):
        T.RunConfig(out=str(tmp_path / "r"), arm_reach=0.3).validated()
    with pytest.raises(ValueError, match="heavy-share"):
        T.RunConfig(out=str(tmp_path / "r"), variant="sl", heavy_share=2.0).validated()


def test_a_run_config_names_every_refusal_at_once(tmp_path):
    with pytest.raises(ValueError) as err:
        T.RunConfig(out=str(tmp_path / "r"), variant="baseline", heavy_share=0.5, push_impulse=-1.0,
                    bar_episodes=0, init_from=str(tmp_path / "nowhere")).validated()
    text = str(err.value)
    for part in ("bar_episodes 0", "heavy_share needs variant 'sl'", "push_impulse -1.0", "init_from"):
        assert part in text, (part, text)
    with pytest.raises(ValueError, match="arm_freq .* has no effect without arm_motion"):
        T.RunConfig(out=str(tmp_path / "r"), arm_freq=(0.2, 1.0)).validated()
    with pytest.raises(ValueError, match="unknown recipe 'thesis'; allowed"):
        T.RunConfig(out=str(tmp_path / "r"), recipe="thesis").validated()
    with pytest.raises(FileNotFoundError, match="is not a policy folder"):  # the only refusal: a missing folder
        T.RunConfig(out=str(tmp_path / "r"), init_from=str(tmp_path / "nowhere")).validated()
