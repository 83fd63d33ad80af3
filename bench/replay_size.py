"""Size and build time of the offline HTML replay (husls_lib.replay) of shipped 10 s trials.

    python bench/replay_size.py [--stride 1 2]

Prints, for the seed-0 trial of each shipped laden and baseline cell, the page's size (MB) and
the seconds to build it, per frame stride. Budget (issue: an offline HTML replay): <= 10 MB per
10 s trial at stride 1 (every 20 ms control step), so a replay can be mailed or inlined in a
notebook.
"""
import argparse
import time

from husls_lib import replay as RL
from husls_lib import recording as RC
from husls_lib.paths import RESULTS_DIR

BUDGET_MB = 10.0  # per 10 s trial at stride 1

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--stride", type=int, nargs="+", default=[1, 2])
p.add_argument("--cells", nargs="+", default=["baseline", "neutral", "neutral_balanced"])
args = p.parse_args()
for cell in args.cells:
    res = RC.load_results(RESULTS_DIR / f"{cell}.npz")
    seconds = float(res["valid"][0].sum()) * float(res["meta"]["control_dt_s"])
    for stride in args.stride:
        t = time.time()
        page = RL.replay_html(res, RL.ReplayConfig(trial=0, stride=stride))
        mb = len(page.encode()) / 1e6
        per10 = mb * 10.0 / seconds
        flag = "" if stride != 1 else (" (within budget)" if per10 <= BUDGET_MB else f" OVER the {BUDGET_MB:g} MB budget")
        print(f"{cell:18s} stride {stride}: {mb:5.2f} MB for {seconds:g} s ({per10:.2f} MB per 10 s){flag}, "
              f"built in {time.time() - t:.1f} s")
