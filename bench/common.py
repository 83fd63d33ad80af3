"""Shared helpers of the benchmark scripts (not part of husls_lib)."""
from __future__ import annotations

import os
import platform
import resource
import subprocess
import time


def peak_rss_gib() -> float:
    """Peak resident memory of this process so far (GiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20


def header(title: str) -> str:
    cpu = "unknown CPU"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    return (f"# {title}\n# {time.strftime('%Y-%m-%d %H:%M')} | {platform.node()} | {cpu} | "
            f"{os.cpu_count()} cores | git {rev or 'unknown'}")


def _cpu_times() -> list[int]:
    with open("/proc/stat") as fh:  # user nice system idle iowait irq softirq steal ...
        return [int(v) for v in fh.readline().split()[1:]]


class StealMeter:
    """Share of CPU time the hypervisor took from this VM ("steal") since construction:
    on a shared host it slows every figure a bench prints, so benches print it too."""

    def __init__(self):
        self.start = _cpu_times()

    def share(self) -> float:
        d = [b - a for a, b in zip(self.start, _cpu_times())]
        return d[7] / max(sum(d[:8]), 1) if len(d) > 7 else float("nan")

    def line(self) -> str:
        return f"CPU time stolen by the hypervisor during this bench: {self.share():.0%}"


def bench_config(**overrides):
    """The ``cpu`` preset with one checkpoint (at the end) plus ``overrides``, for
    ``husls_lib.train.RunConfig(train_config=...)``. A 30 M-step ``cpu`` run saves every
    1.5 M steps; a bench run of a few updates with the preset's 20 checkpoints would save
    after every update and count the saves as training time."""
    import dataclasses

    from husls_lib import train as T

    return dataclasses.replace(T.PRESETS["cpu"], num_checkpoints=1, **overrides)


def steady_log_sps(log: dict) -> float:
    """Median env steps/s of a ``husls_lib.policy_files.read_log`` log, skipping the first two rows
    (JIT and brax's second-epoch re-compile) when there are enough."""
    import numpy as np

    sps = log["steps_per_s"][2:] if len(log["steps_per_s"]) > 3 else log["steps_per_s"]
    return float(np.median(sps))


class PPOTimer:
    """``progress_fn`` for brax PPO that records (wall time, env steps) of every training log."""

    def __init__(self):
        self.t0 = time.time()
        self.points: list[tuple[float, int]] = []

    def __call__(self, step, metrics):
        if "episode/sum_reward" in metrics or "training/sps" in metrics:
            self.points.append((time.time() - self.t0, int(step)))

    def first_update_s(self) -> float:
        return self.points[0][0] if self.points else float("nan")

    def steady_sps(self, skip: int = 2) -> float:
        """Env steps/s between the ``skip``-th log and the last (after JIT and re-compiles)."""
        pts = self.points[skip:] if len(self.points) > skip + 1 else self.points
        if len(pts) < 2:
            return float("nan")
        (t0, s0), (t1, s1) = pts[0], pts[-1]
        return (s1 - s0) / max(t1 - t0, 1e-9)
