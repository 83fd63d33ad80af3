"""Fan-out of independent jobs on Ray: scenario-trial batches and training seeds.

The serial path stays the default everywhere (notebooks, tests, ``workers=1``). :func:`ray_map`
runs a module-level function over argument tuples as Ray tasks and returns the results in item
order: on an embedded local Ray (``ray.init`` on this machine's cores) by default, or on a running
cluster with ``address`` (``"auto"`` on a cluster node, or ``"HOST:6379"``). A cluster is started
as Ray's own documentation says: ``ray start --head`` on one node and ``ray start
--address=HEAD:6379`` on the others; on SLURM, Ray's "Deploying on Slurm" guide (the head in the
first task of the allocation, workers in the rest, then the driver with ``--ray-address auto``).
Every job depends on its arguments alone, so the numbers equal the serial path's
(tests/test_fanout.py, on a local Ray with 2 CPUs).

    python -m husls_lib.scenarios --seeds 30 --ray                      # trials as Ray tasks
    python -m husls_lib.train ... --seeds 0 1 2                       # train.train_seeds: <out>_s0, ...

This module imports nothing from the package (the trainer and the scenario runner call it).
"""
from __future__ import annotations


def ray_map(fn, items, address: str | None = None, num_cpus: int | None = None, cpus_per_task: float = 1.0,
            progress: bool = False, desc: str = "jobs") -> list:
    """``[fn(*args) for args in items]`` as Ray tasks (each ``cpus_per_task`` CPUs), in item order.
    Starts (and afterwards stops) an embedded local Ray with ``num_cpus`` CPUs when none is
    running and ``address`` is None; joins the cluster at ``address`` otherwise."""
    import ray

    items = [tuple(a) for a in items]
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, num_cpus=None if address else num_cpus, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    try:
        task = ray.remote(num_cpus=cpus_per_task)(fn)
        refs = [task.remote(*a) for a in items]
        if progress:
            from tqdm.auto import tqdm
            pending, bar = list(refs), tqdm(total=len(refs), desc=f"{desc} (ray)", unit="job")
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                bar.update(len(done))
            bar.close()
        return ray.get(refs)
    finally:
        if started:
            ray.shutdown()
