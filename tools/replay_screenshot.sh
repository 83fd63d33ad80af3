#!/usr/bin/env bash
# figures/replay.png: the offline HTML replay of the shipped dynamic-balancing cell's seed-0 trial,
# as headless Chromium (Debian's chromium, SwiftShader WebGL, no network) draws it ~4 s in.
set -euo pipefail
cd "$(dirname "$0")/.."
python -m husls_lib.view --recording data/study/neutral_balanced.npz --html runs/view/neutral_balanced_seed0.html
unshare -n chromium --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
  --window-size=1000,600 --virtual-time-budget=14000 --screenshot="$PWD/figures/replay.png" \
  "file://$PWD/runs/view/neutral_balanced_seed0.html"
