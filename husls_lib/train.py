"""PPO training of the walking policy (thesis §2.2.1, §3.1) with brax.

:func:`train` reads top to bottom: run config -> preset -> environment (with curriculum) ->
brax PPO with tanh MLPs (thesis: policy [1024, 512, 256], the ``paper`` preset; ``cpu``:
[256, 128]; gamma = 0.99) -> CSV log, orbax checkpoints at every curriculum-stage boundary
and at the end -> :func:`load_policy`. A run is one frozen :class:`RunConfig`; the CLI is
derived from its fields::

    python -m husls_lib.train --preset cpu --variant sl --out runs/NAME [--resume]

or in Python ``train(RunConfig(out="runs/NAME", preset="cpu", variant="sl"))``.

Presets: ``smoke`` (CI, < 3 min including JIT), ``cpu`` (this laptop-class CPU, hours),
``paper`` (500 M steps, for GPUs: brax spreads the envs over all local jax devices; for
several hosts pass ``--distributed`` to call ``jax.distributed.initialize()`` first).

Resuming restores the policy, value network and observation normaliser from the latest
checkpoint and continues the curriculum at that step; the optimiser state (Adam moments)
is not in brax's checkpoints and restarts.
"""
from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import time
from pathlib import Path

import jax
import numpy as np

from husls_lib import commands as CM
from husls_lib import curriculum as CU
from husls_lib import paths as P
from husls_lib import reward as RW
from husls_lib import writes as W
from husls_lib.cli import run_main
from husls_lib.env import EnvConfig, WalkEnv, wrap_for_training
from husls_lib.policy_files import META_NAME, checkpoint_layers, latest_checkpoint, log_columns, warm_start_params
from husls_lib.run_folder import BarCheck, BarMet, Checkpointer, RunLog, RunMeta, check_observation_size, check_resume, prepare_out
from husls_lib import evaluate as EV
from husls_lib.walking_bar import EvalConfig, bar_condition_names
from husls_lib.fanout import ray_map
from husls_lib.policy_files import read_run

TERMS = RW.TERMS
LOG_COLUMNS = log_columns()
BAR_CHECK_SEED = 10_000  # first episode seed of the --bar-every checks (evaluate's bar uses 0..99)


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """A training preset. Steps are env (control) steps."""
    num_timesteps: int                 # total env steps
    num_envs: int                      # parallel environments
    policy_layers: tuple               # policy MLP hidden sizes (thesis: 1024, 512, 256)
    value_layers: tuple                # value MLP hidden sizes
    episode_length: int = 500          # control steps (10 s)
    unroll_length: int = 20            # steps per PPO rollout segment
    batch_size: int = 256              # minibatch size (segments)
    num_minibatches: int = 8           # minibatches per update
    num_updates_per_batch: int = 4     # epochs over each batch
    learning_rate: float = 3e-4        # Adam
    entropy_cost: float = 1e-3
    discounting: float = 0.99          # gamma (thesis)
    reward_scaling: float = 0.1        # rewards are ~5 per step
    clipping_epsilon: float = 0.2
    max_grad_norm: float = 1.0
    num_checkpoints: int = 10          # evaluation points (checkpoints at stage boundaries + end)
    log_every: int = 0                 # env steps between CSV rows (0: once per update)
    backend: str = "native"            # physics: "native" (CPU cores) or "mjx" (GPUs)


PRESETS: dict[str, TrainConfig] = {
    "smoke": TrainConfig(num_timesteps=8_192, num_envs=16, policy_layers=(64, 64),
                         value_layers=(64, 64), episode_length=100, unroll_length=8,
                         batch_size=16, num_minibatches=4, num_updates_per_batch=1,
                         num_checkpoints=1),  # one epoch: no second compile in CI
    # cpu: (256, 128) nets learn per sample like (512, 256, 128) on the baseline (both meet the
    # bar at 6.39 M steps, data/experiments/baseline_layers_256_128) at ~1.5-1.8x the env steps/s;
    # a curriculum policy with them tolerates the balancer's arm motion less (docs/results.md "Walking
    # policies"): for the dynamic scenario train with --layers 512 256 128, as the shipped one
    "cpu": TrainConfig(num_timesteps=30_000_000, num_envs=512, policy_layers=(256, 128),
                       value_layers=(256, 128), batch_size=256, num_minibatches=8,
                       num_checkpoints=20),
    "paper": TrainConfig(num_timesteps=500_000_000, num_envs=8192, policy_layers=(1024, 512, 256),
                         value_layers=(1024, 512, 256), batch_size=1024, num_minibatches=32,
                         num_checkpoints=50, backend="mjx"),
}


def preset(name: str, num_timesteps: int | None = None, layers: tuple | None = None,
           epochs: int | None = None) -> TrainConfig:
    """A named preset, optionally with another step budget, hidden-layer sizes (both the
    policy and the value MLP) or number of SGD epochs per batch."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; allowed: {list(PRESETS)}")
    return _overridden(PRESETS[name], num_timesteps, layers, epochs)


def _overridden(cfg: TrainConfig, num_timesteps, layers, epochs) -> TrainConfig:
    if num_timesteps is not None:
        if num_timesteps <= 0:
            raise ValueError(f"num_timesteps {num_timesteps!r} must be > 0")
        cfg = dataclasses.replace(cfg, num_timesteps=int(num_timesteps))
    if layers is not None:
        if not layers or any(int(h) != h or h <= 0 for h in layers):
            raise ValueError(f"layers {layers!r} must be one or more positive integers")
        cfg = dataclasses.replace(cfg, policy_layers=tuple(int(h) for h in layers),
                                  value_layers=tuple(int(h) for h in layers))
    if epochs is not None:
        if int(epochs) != epochs or epochs <= 0:
            raise ValueError(f"epochs {epochs!r} must be a positive integer")
        cfg = dataclasses.replace(cfg, num_updates_per_batch=int(epochs))
    return cfg


# The shipped recipes: name -> the RunConfig fields it sets (``--recipe NAME``; a field the command
# line leaves at its default takes the recipe's value). Each starts from a policy: ``--init-from``.
WALKING_CONDITIONS = ("static_reach", "neutral", "random_arms", "balancer", "balancer_4x")  # the thesis bar's
RECIPES: dict[str, dict] = {
    # the thesis curriculum (from baseline_s<k>): the study's laden policies, held to the walking bar
    "curriculum": dict(steps=30_000_000, layers=(512, 256, 128), max_root_deviation=0.5, root_weight=2.0,
                       max_site_deviation=0.15, arm_motion=0.3, bar_every=1_000_000, bar_episodes=30,
                       bar_conditions=WALKING_CONDITIONS),
    # then the envelope (from curriculum_s<k>): the walker for arm work, held to the full bar (envelope
    # conditions per mass tercile included): the final stage with the reach pose and 30 kg drawn more
    # often, feasible arm motions (sines up to the all-joints corner, reaches), pushes up to 80 N s; the
    # sines at 0.2-1 Hz, where the feasible filter lets them reach their amplitude (above ~0.4 Hz Gen3's
    # speed cuts a 0.5 rad sine short: the bar's arm_gen3_feasible sweeps 0.5 rad at 0.2-0.39 Hz)
    # (since 2026-12-25 the 30 M cap, and push_lateral checked on 90 episodes: docs/methods.md says why)
    "envelope": dict(steps=30_000_000, layers=(512, 256, 128), max_root_deviation=1.0, root_weight=2.0,
                     max_site_deviation=0.15, curriculum_stage=5, pose_weights=("static_reach=3", "neutral=2"),
                     heavy_share=0.4, arm_motion=0.5, arm_freq=(0.2, 1.0), arm_motion_from_stage=1, arm_motion_share=0.8,
                     arm_corner=0.5, arm_reach=0.3, feasible_arms=True, push_impulse=80.0,
                     bar_every=2_000_000, bar_episodes=30, bar_more_episodes=("push_lateral=90",)),
}

SEED_FIELD = "{seed}"  # in --init-from: each seed's own warm start (e.g. data/policies/baseline_s{seed})


def parse_pose_weights(items, what: str = "pose weight", form: str = "NAME=WEIGHT, e.g. static_reach=3") -> tuple:
    """``("static_reach=3", "neutral=2")`` -> ``(("static_reach", 3.0), ("neutral", 2.0))``;
    ``ValueError`` naming a malformed item (names and weights are checked by the curriculum)."""
    out = []
    for item in items:
        name, sep, w = str(item).partition("=")
        try:
            weight = float(w)
        except ValueError:
            weight = None
        if not sep or not name or weight is None:
            raise ValueError(f"{what} {item!r} must read {form}")
        out.append((name, weight))
    return tuple(out)


def parse_bar_more_episodes(items, variant: str = "sl") -> dict:
    """``("push_lateral=90",)`` -> ``{"push_lateral": 90}`` (those conditions' episodes in the ``--bar-every``
    checks); ``ValueError`` naming a malformed item, a count < 1 or a condition the variant lacks."""
    pairs = parse_pose_weights(items, "bar episodes", "NAME=EPISODES, e.g. push_lateral=90")
    if bad := [f"{n}={k:g}" for n, k in pairs if k != int(k) or k < 1]:
        raise ValueError(f"bar_more_episodes {bad} must give an integer >= 1 episodes")
    if pairs:
        bar_condition_names(variant, [n for n, _ in pairs])
    return {n: int(k) for n, k in pairs}


def _opt(default, help: str, cli: bool = True, **argparse_kw):
    """A :class:`RunConfig` field (:func:`husls_lib.commands.option`)."""
    return CM.option(default, help, cli=cli, **argparse_kw)


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """One training run: everything ``python -m husls_lib.train`` takes (the CLI is derived
    from these fields, ``run.json`` stores them, ``--resume`` compares them)."""
    out: str = CM.option(None, "run folder (log.csv, checkpoints/, run.json)", path=True, always=True, required=True)
    preset: str = CM.option("cpu", "training preset", always=True, choices=list(PRESETS))
    variant: str = CM.option("sl", "baseline (H1 alone) or sl (H1 + SLs, curriculum)", always=True,
                             choices=["baseline", "sl"])
    seed: int = _opt(0, "PPO seed")
    steps: int | None = _opt(None, "env steps in total (None: the preset's)")
    layers: tuple | None = _opt(None, "hidden sizes of the policy and value MLPs (None: the preset's)",
                                nargs="+", type=int)
    epochs: int | None = _opt(None, "SGD epochs per batch (None: the preset's)")
    backend: str | None = _opt(None, "physics backend (None: the preset's; paper uses mjx)",
                               choices=["native", "mjx"])
    max_root_deviation: float | None = _opt(None, "m; end episodes whose root strays this far from the "
                                            "reference path (off)")
    root_weight: float = _opt(0.0, "weight of our root heading/velocity term (0: thesis reward)")
    max_site_deviation: float | None = _opt(None, "m; end episodes whose mean relative-site error exceeds "
                                            "this (off)")
    arm_motion: float | None = _opt(None, "rad; move the SL arms randomly (sines, 0.5-3 Hz) up to this "
                                    "per joint (off)", metavar="RAD")
    arm_motion_from_stage: int = _opt(3, "1-based curriculum stage from which the arms move")
    arm_freq: tuple = _opt((0.5, 3.0), "Hz, (low, high) of the arm sines' per-joint frequency (through "
                           "--feasible-arms a sine above ~0.4 Hz reaches less than 0.5 rad)", nargs=2, type=float,
                           metavar="HZ")
    arm_corner: float = _opt(0.0, "share of moving-arm episodes with every joint at --arm-motion (the "
                             "all-joints-large corner)", metavar="SHARE")
    arm_motion_share: float = _opt(0.8, "share of episodes with moving arms once they move (the rest hold "
                                   "the episode's pose)", metavar="SHARE")
    arm_reach: float = _opt(0.0, "share of moving-arm episodes that reach instead: one arm to a task pose and "
                            "back (min-jerk, within Gen3's speed; pick-like)", metavar="SHARE", low=0.0, high=1.0)
    heavy_share: float = _opt(0.0, "share of episodes whose SL mass is drawn from the top third of the stage's "
                              "range (30 kg more often)", metavar="SHARE", low=0.0, high=1.0)
    feasible_arms: bool = _opt(False, "pass the arm motion through the feasibility filter (husls_lib.feasible: "
                               "ramped in from the pose, within Gen3's joint speeds; off: the shipped recipes)")
    push_impulse: float | None = _opt(None, "N s; push the pelvis in half the episodes, impulse U(0, this), "
                                      "any horizontal direction, 0.2 s, at t ~ U(1, 8) s (off)", metavar="NS")
    curriculum_stage: int | None = _opt(None, "hold this 1-based curriculum stage for the whole run "
                                        "(fine-tuning on the final task; None: the full schedule)")
    pose_weights: tuple = _opt((), "relative draw weights of the held stage's poses, NAME=W ... (others 1; "
                               "needs --curriculum-stage)", metavar="NAME=W")
    reward_kernel: str = _opt("sum", "sum: ours; mean: LocoMuJoCo's MimicReward kernel and alphas",
                              choices=list(RW.KERNELS))
    init_from: str | None = CM.option(None, "warm-start from this policy folder (e.g. data/policies/baseline)",
                                      path=True)
    bar_every: int | None = _opt(None, "env steps between walking-bar checks after the last curriculum "
                                 "stage; stop at the first pass (--steps is then the cap; off)", metavar="STEPS")
    bar_episodes: int = _opt(10, "episodes per condition in those checks (evaluate's criteria)")
    bar_more_episodes: tuple = _opt((), "CONDITION=N ...: N episodes of that condition in those checks instead "
                                    "(envelope recipe: push_lateral=90, ~30 per SL-mass tercile)", metavar="CONDITION=N")
    bar_conditions: tuple | None = _opt(None, "the conditions those checks need (None: every condition of the "
                                        "variant, the envelope's included)", metavar="CONDITION")
    recipe: str | None = _opt(None, "a shipped recipe (train.RECIPES: curriculum, envelope): its options, "
                              "where these are left at their default", choices=list(RECIPES))
    resume: bool = _opt(False, "continue the run in --out from its newest checkpoint")
    overwrite: bool = _opt(False, "replace a run already in --out (its checkpoints, log and run.json)")
    tensorboard: bool = _opt(False, "also log the CSV's scalars to <out>/tensorboard (tensorboardX)")
    train_config: TrainConfig | None = _opt(None, "a TrainConfig instead of the preset (benches, tests; "
                                            "steps/layers/epochs still apply)", cli=False)

    def __post_init__(self):
        """A named recipe's values fill the fields left at their default."""
        for k, v in RECIPES.get(self.recipe, {}).items():
            if getattr(self, k) == self.__dataclass_fields__[k].default:
                object.__setattr__(self, k, v)

    def training(self) -> TrainConfig:
        """The PPO settings: the preset (or ``train_config``) with this run's overrides."""
        base = self.train_config or preset(self.preset)
        cfg = _overridden(base, self.steps, self.layers, self.epochs)
        return dataclasses.replace(cfg, backend=self.backend) if self.backend else cfg

    def arm_motion_config(self) -> CU.ArmMotionConfig | None:
        return (None if self.arm_motion is None else
                CU.ArmMotionConfig(max_amplitude=self.arm_motion, freq_range=tuple(float(f) for f in self.arm_freq),
                                   from_stage=self.arm_motion_from_stage,
                                   probability=self.arm_motion_share, corner_share=self.arm_corner,
                                   feasible=self.feasible_arms, reach_share=self.arm_reach))

    def push_config(self) -> CU.PushRandomization | None:
        return None if self.push_impulse is None else CU.PushRandomization(impulse_range=(0.0, self.push_impulse))

    def curriculum(self, total_steps: int) -> CU.CurriculumConfig | None:
        if self.variant != "sl":
            return None
        if self.curriculum_stage is not None:
            return CU.single_stage(total_steps, self.curriculum_stage, parse_pose_weights(self.pose_weights),
                                   self.heavy_share)
        return CU.CurriculumConfig(total_steps=total_steps, heavy_share=self.heavy_share)

    def reward(self) -> RW.RewardConfig:
        w = float(self.root_weight)
        return (RW.locomujoco_config(w_root=w) if self.reward_kernel == "mean"
                else RW.RewardConfig(w_root=w, kernel=self.reward_kernel)).validated()

    def env(self, cfg: TrainConfig, start_step: int = 0) -> EnvConfig:
        """The training env of this run at ``start_step`` (the curriculum spans ``cfg``'s steps)."""
        return EnvConfig(variant=self.variant, curriculum=self.curriculum(cfg.num_timesteps), num_envs=cfg.num_envs,
                         start_step=start_step, episode_length=cfg.episode_length,
                         max_root_deviation=self.max_root_deviation, backend=cfg.backend,
                         max_site_deviation=self.max_site_deviation, arm_motion=self.arm_motion_config(),
                         push=self.push_config(), reward=self.reward()).validated()

    def validated(self) -> "RunConfig":
        """Self, or one ``ValueError`` naming every refusal at once (``FileNotFoundError`` when the
        only refusals are missing folders); nothing is written."""
        missing, bad = self.refusals()
        if bad or missing:
            raise (ValueError if bad else FileNotFoundError)("refused: " + "; ".join(bad + missing))
        return self

    def refusals(self) -> tuple[list[str], list[str]]:
        """(missing files, other refusals) of this run's options, each naming the value and what is
        allowed: the rules are rows, checked all at once."""
        moving, held = self.arm_motion is not None, self.curriculum_stage is not None
        default = {f.name: f.default for f in dataclasses.fields(self)}
        n_stages = 1 if held else CU.CurriculumConfig(total_steps=1).n_stages
        missing = [msg for broken, msg in (
            (self.init_from is not None and SEED_FIELD not in str(self.init_from) and not Path(self.init_from).is_dir(),
             f"init_from {str(self.init_from)!r} is not a policy folder"),
            (self.resume and self.out is not None and not (Path(self.out) / META_NAME).is_file(),
             f"--resume: {Path(str(self.out)) / META_NAME} is missing, so the run's settings are unknown"),
        ) if broken]
        bad = [msg for broken, msg in (
            (self.out is None, "out (the run folder) is required"),
            (self.preset not in PRESETS, f"unknown preset {self.preset!r}; allowed: {list(PRESETS)}"),
            (self.recipe is not None and self.recipe not in RECIPES,
             f"unknown recipe {self.recipe!r}; allowed: {list(RECIPES)}"),
            (not (np.isfinite(self.root_weight) and self.root_weight >= 0),
             f"root_weight {self.root_weight!r} must be a finite number >= 0"),
            (self.resume and self.overwrite, "resume and overwrite exclude each other"),
            (self.resume and self.init_from is not None, "init_from starts a new run; it cannot be combined with resume"),
            (self.bar_every is not None and (int(self.bar_every) != self.bar_every or self.bar_every <= 0),
             f"bar_every {self.bar_every!r} must be a positive number of env steps"),
            (self.bar_conditions is not None and self.bar_every is None,
             f"bar_conditions {list(self.bar_conditions or ())} have no effect without bar_every"),
            (int(self.bar_episodes) != self.bar_episodes or self.bar_episodes < 1,
             f"bar_episodes {self.bar_episodes!r} must be an integer >= 1"),
            (bool(self.bar_more_episodes) and self.bar_every is None,
             f"bar_more_episodes {list(self.bar_more_episodes)} have no effect without bar_every"),
            (held and self.variant != "sl", "curriculum_stage needs variant 'sl' (the baseline has no curriculum)"),
            (not moving and self.arm_motion_from_stage != default["arm_motion_from_stage"],
             f"arm_motion_from_stage {self.arm_motion_from_stage} has no effect without arm_motion"),
            (not moving and self.arm_motion_share != default["arm_motion_share"],
             f"arm_motion_share {self.arm_motion_share} has no effect without arm_motion"),
            (not moving and self.arm_corner, f"arm_corner {self.arm_corner} has no effect without arm_motion"),
            (not moving and tuple(self.arm_freq) != default["arm_freq"],
             f"arm_freq {list(self.arm_freq)} has no effect without arm_motion"),
            (not moving and self.feasible_arms, "feasible_arms has no effect without arm_motion"),
            (not moving and bool(self.arm_reach), f"arm_reach {self.arm_reach} has no effect without arm_motion"),
            (moving and not 1 <= self.arm_motion_from_stage <= n_stages,
             f"arm_motion_from_stage {self.arm_motion_from_stage} must be a stage in 1..{n_stages}"),
            (bool(self.pose_weights) and not held,
             f"pose_weights {list(self.pose_weights)} need --curriculum-stage (the held stage whose poses they weigh)"),
            (self.variant != "sl" and bool(self.heavy_share),
             "heavy_share needs variant 'sl' (the baseline carries no SL mass)"),
            (self.push_impulse is not None and not (np.isfinite(self.push_impulse) and 0 < self.push_impulse <= 500),
             f"push_impulse {self.push_impulse!r} N s must be in (0, 500]"),
        ) if broken]
        checks = [lambda: CM.check_bounds(self), lambda: parse_pose_weights(self.pose_weights),
                  lambda: parse_bar_more_episodes(self.bar_more_episodes, self.variant)]
        if self.bar_conditions is not None:
            checks.append(lambda: bar_condition_names(self.variant, self.bar_conditions))
        if held:
            checks.append(lambda: CU.single_stage(1, self.curriculum_stage))
        if not bad and not missing:  # env, curriculum and reward values, once the options agree
            checks.append(lambda: self.env(self.training()))
        for check in checks:
            try:
                check()
            except ValueError as err:
                bad.append(str(err).removeprefix("refused: "))
        return missing, bad

    def bar_config(self):
        """The :class:`husls_lib.evaluate.EvalConfig` of the ``--bar-every`` checks: the bar's
        criteria and conditions, ``bar_episodes`` per condition, bar physics only, on episode
        seeds from 10 000 (disjoint from ``evaluate``'s 0..99: the stop does not peek at the final bar)."""
        return EvalConfig(episodes=self.bar_episodes, cross_physics=(), seed=BAR_CHECK_SEED).validated()

    def evals(self, cfg: TrainConfig, start_step: int) -> int:
        """brax's ``num_evals`` (checkpoint callbacks): the preset's, or more so that the
        callbacks come at most ``bar_every`` env steps apart."""
        n = cfg.num_checkpoints
        if self.bar_every is not None:
            n = max(n, -(-(cfg.num_timesteps - start_step) // int(self.bar_every)))
        return n + 1

    def command(self) -> str:
        """The ``python -m husls_lib.train`` line that repeats this run (defaults left out)."""
        return CM.command("python -m husls_lib.train", self) + (
            " (train_config given in code)" if self.train_config is not None else "")

    def as_json(self) -> dict:
        """The fields as plain JSON values (paths relative to the repository)."""
        d = json.loads(json.dumps(dataclasses.asdict(self), default=str))
        d.update(out=P.repo_relative(self.out), init_from=P.repo_relative(self.init_from) if self.init_from else None)
        return d


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """One ``--option`` per CLI field of :class:`RunConfig` (:func:`husls_lib.commands.add_arguments`)."""
    CM.add_arguments(parser, RunConfig)


def run_from_args(args: argparse.Namespace) -> RunConfig:
    """The :class:`RunConfig` of parsed :func:`add_run_arguments` options."""
    return CM.from_args(RunConfig, args)


def network_factory(cfg: TrainConfig):
    """brax PPO networks with the thesis activation (tanh)."""
    from brax.training.agents.ppo import networks as ppo_networks

    return functools.partial(ppo_networks.make_ppo_networks,
                             policy_hidden_layer_sizes=tuple(cfg.policy_layers),
                             value_hidden_layer_sizes=tuple(cfg.value_layers),
                             activation=jax.nn.tanh)


def jit_init(factory):
    """``factory`` whose networks' ``init`` functions are jitted: brax runs them eagerly, one
    XLA compile per operation (0.7-2.7 s of the time to the first update, bench/README.md)."""
    def make(*args, **kwargs):
        nets = factory(*args, **kwargs)
        return nets.replace(**{k: dataclasses.replace(n, init=jax.jit(n.init)) for k, n in
                               (("policy_network", nets.policy_network),
                                ("value_network", nets.value_network))})
    return make


def ppo_settings(cfg: TrainConfig) -> dict:
    """brax ``ppo.train`` keyword arguments for the PPO hyper-parameters of preset ``cfg``
    (batch shape, optimiser, loss, networks; not the env, step budget or callbacks)."""
    return dict(episode_length=cfg.episode_length, num_envs=cfg.num_envs,
                learning_rate=cfg.learning_rate, entropy_cost=cfg.entropy_cost,
                discounting=cfg.discounting, unroll_length=cfg.unroll_length,
                batch_size=cfg.batch_size, num_minibatches=cfg.num_minibatches,
                num_updates_per_batch=cfg.num_updates_per_batch, normalize_observations=True,
                reward_scaling=cfg.reward_scaling, clipping_epsilon=cfg.clipping_epsilon,
                max_grad_norm=cfg.max_grad_norm, network_factory=jit_init(network_factory(cfg)))


class NoEvalEnv:
    """Stand-in for brax PPO's evaluation env. Training runs with ``run_evals=False`` (the
    policy check is :mod:`husls_lib.evaluate`), yet brax's ``Evaluator`` still compiles a
    batched reset of its env at start-up: ~1 s of the time to the first update with our
    env, ~0 with this one. Its ``step`` is never called."""
    def __init__(self, observation_size: int, action_size: int):
        self.observation_size, self.action_size, self.backend = observation_size, action_size, "none"

    def reset(self, rng):
        from brax.envs.base import State

        zero = jax.numpy.zeros(())
        return State(zero, jax.numpy.zeros(self.observation_size), zero, zero, {}, {})

    def step(self, state, action):
        raise NotImplementedError("evaluation inside ppo.train is off; use husls_lib.evaluate")


def train(run: RunConfig, progress: bool = True) -> dict:
    """Train a walking policy (:class:`RunConfig` ``run``); returns the run metadata (also
    written to ``<out>/run.json``) plus the final ``params`` (normaliser, policy, value).

    ``variant="baseline"``: unladen H1 (no curriculum); ``"sl"``: H1 + SLs through the
    mass/pose curriculum spanning the run's steps. The options that deviate from the thesis
    (root/site termination, root term, arm motion, LocoMuJoCo kernel, warm start) are named
    in the deviations table of docs/results.md ("Walking policies").
    """
    t0 = time.time()  # wall times (and the time to the first update) count from here
    run = run.validated()
    if run.init_from is not None and SEED_FIELD in str(run.init_from):
        raise ValueError(f"init_from {run.init_from!r} names {SEED_FIELD}: train the seeds with seed_runs / --seeds")
    cfg = run.training()
    check_devices(cfg)
    out = P.check_output(run.out).resolve()  # orbax needs absolute paths
    # a second writer of this folder is refused (--overwrite too); a new folder that a refusal
    # left empty is removed again (writes.folder_lock)
    with W.folder_lock(out):
        return _train_locked(run, cfg, out, t0, progress)


def _train_locked(run: RunConfig, cfg: TrainConfig, out: Path, t0: float, progress: bool) -> dict:
    """:func:`train` once ``out`` is locked: every check before the first file is written."""
    from brax.training.agents.ppo import checkpoint as ppo_checkpoint
    from brax.training.agents.ppo import train as ppo

    start_step, restore, old_meta = 0, None, {}
    if run.resume:  # the run's own settings and the newest complete checkpoint
        old_meta = read_run(out)
        path, start_step = latest_checkpoint(out)
        if start_step >= cfg.num_timesteps:
            raise ValueError(f"{out} already has {start_step} >= {cfg.num_timesteps} steps")
        cfg, env_cfg = check_resume(old_meta, out, run.variant, run.env(cfg, start_step), cfg, run.layers)
        restore = ppo_checkpoint.load(path)
    else:
        env_cfg = run.env(cfg)
    env = WalkEnv(env_cfg)
    if run.resume:  # the checkpoint must fit this env before anything is written
        check_observation_size(path, env.observation_size, out, run.variant)
    if run.init_from is not None:
        restore = warm_start_params(run.init_from, env.observation_size)
        have = checkpoint_layers(run.init_from)
        if have != (tuple(cfg.policy_layers), tuple(cfg.value_layers)):
            raise ValueError(f"init_from {run.init_from} has hidden layers {list(have[0])} (value {list(have[1])}), "
                             f"this run {list(cfg.policy_layers)}: pass --layers {' '.join(map(str, have[0]))}")
    prepare_out(out, run.resume, run.overwrite)
    boundaries = list(env_cfg.curriculum.boundaries) if env_cfg.curriculum else []
    net_config = ppo_checkpoint.network_config(env.observation_size, env.action_size, True, network_factory(cfg))

    # --- run.json, log, checkpoints -------------------------------------------------
    meta = RunMeta(out, t0, old_meta, run, cfg, env_cfg, boundaries, start_step)
    log = RunLog(out, t0, start_step, cfg.num_timesteps, env_cfg.curriculum, run.resume, progress,
                 run.tensorboard, f"PPO {run.variant}")
    more = parse_bar_more_episodes(run.bar_more_episodes, run.variant)
    check = functools.partial(EV.check_bar, episodes=more) if more else EV.check_bar
    bar = (None if run.bar_every is None else
           BarCheck(out, run.bar_every, boundaries[-1] if boundaries else 0, run.bar_config(), meta, check,
                    progress, run.bar_conditions))
    ckpts = Checkpointer(out, net_config, boundaries, start_step, meta, after_save=bar)

    # --- PPO ----------------------------------------------------------------------
    steps_per_update = cfg.batch_size * cfg.unroll_length * cfg.num_minibatches
    try:
        make_policy, params, _ = ppo.train(
            environment=env, num_timesteps=cfg.num_timesteps - start_step, wrap_env_fn=wrap_for_training,
            **ppo_settings(cfg), seed=run.seed, eval_env=NoEvalEnv(env.observation_size, env.action_size),
            num_evals=run.evals(cfg, start_step), run_evals=False, log_training_metrics=True,
            training_metrics_steps=cfg.log_every or steps_per_update,
            progress_fn=log, policy_params_fn=ckpts, restore_params=restore)
    except BarMet:  # the walking bar passed (--bar-every): its checkpoint is the run's last
        params = ckpts.params
    except BaseException as err:  # run.json says how the run ended (Ctrl-C: "interrupted")
        log.close()
        meta.write(ckpts.prev, "interrupted" if isinstance(err, KeyboardInterrupt) else "failed",
                   log.first_update_s)
        raise
    ckpts.final(params)
    log.close()
    meta.write(ckpts.prev, "finished", log.first_update_s)
    return dict(meta.data, params=params)


def _train_job(run: RunConfig) -> dict:
    """One training run in a Ray task: its ``run.json`` metadata (the parameters stay in the run
    folder's checkpoints rather than travel back)."""
    meta = train(run, progress=False)
    meta.pop("params", None)
    return meta


def seed_runs(run: RunConfig, seeds) -> list[RunConfig]:
    """The :class:`RunConfig` of each seed: ``run`` with ``seed=s`` into ``<out>_s<s>``; an
    ``init_from`` with ``{seed}`` in it warm-starts each seed from its own policy (the curriculum
    seed ``s`` from baseline seed ``s``)."""
    seeds = [int(s) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds {seeds!r}: give one or more distinct seeds")
    init = run.init_from
    return [dataclasses.replace(run, seed=s, out=f"{run.out}_s{s}",
                                init_from=None if init is None else str(init).replace(SEED_FIELD, str(s))).validated()
            for s in seeds]


def train_seeds(run: RunConfig, seeds, address: str | None = None, cpus_per_task: float = 1.0) -> list[dict]:
    """Independent training runs of ``run`` for each seed as Ray tasks (:func:`husls_lib.fanout.ray_map`;
    :func:`seed_runs` names their folders); each run's metadata, in seed order. A seed's run is
    the same as ``train(seed_runs(run, seeds)[k])`` run serially (tests/test_fanout.py)."""
    return ray_map(_train_job, [(r,) for r in seed_runs(run, seeds)], address=address, cpus_per_task=cpus_per_task,
                   progress=True, desc="training seeds")


def check_devices(cfg: TrainConfig) -> int:
    """The number of local jax devices brax PPO will spread the envs over; ``ValueError`` where
    that cannot work: the native backend steps every env on the host's CPU cores from one
    callback, so it takes one device (use ``backend="mjx"``, as the ``paper`` preset does, for
    several), and ``num_envs`` must split evenly over the devices."""
    n = jax.local_device_count()
    if n > 1 and cfg.backend == "native":
        raise ValueError(f"the native backend runs on one jax device, this process has {n}: use "
                         "--backend mjx (the paper preset's) for several devices, or hide the others "
                         "(CUDA_VISIBLE_DEVICES / XLA_FLAGS)")
    if cfg.num_envs % n:
        raise ValueError(f"num_envs {cfg.num_envs} does not split over {n} jax devices")
    return n


def main() -> None:
    """The command line (derived from :class:`RunConfig`): ``python -m husls_lib.train --help``."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.train", description=CM.summary(__doc__),
                                     formatter_class=CM.HelpFormatter)
    add_run_arguments(parser)
    parser.add_argument("--distributed", action="store_true",
                        help="call jax.distributed.initialize() first (multi-host GPU)")
    parser.add_argument("--seeds", nargs="+", type=int, default=None, metavar="SEED",
                        help="independent runs of these seeds as Ray tasks, into <out>_s<seed> (husls_lib.fanout)")
    parser.add_argument("--ray-address", default=None, help="with --seeds: a running Ray cluster (\"auto\" or "
                        "HOST:6379; default: a local Ray on this machine's cores)")
    parser.add_argument("--cpus-per-seed", type=float, default=1.0, help="with --seeds: CPUs each run reserves")

    def act(args):
        run = run_from_args(args).validated()  # every value checked before any work starts
        P.check_output(run.out)
        if args.ray_address and not args.seeds:
            raise ValueError("--ray-address needs --seeds")
        if run.init_from is not None and SEED_FIELD in str(run.init_from) and not args.seeds:
            raise ValueError(f"init_from {run.init_from!r} names {SEED_FIELD}, which only --seeds fills in")
        if args.seeds:
            for r in seed_runs(run, args.seeds):
                P.check_output(r.out)
            metas = train_seeds(run, args.seeds, args.ray_address, args.cpus_per_seed)
            print(json.dumps([{k: m[k] for k in ("seed", "final_step", "wall_time_s", "bar_met_at_step")}
                              for m in metas]))
            return
        if args.distributed:
            jax.distributed.initialize()
        meta = train(run)
        print(json.dumps({k: meta[k] for k in ("final_step", "wall_time_s", "checkpoints", "bar_met_at_step")}))

    run_main(parser, act)


if __name__ == "__main__":
    main()
