#!/usr/bin/env bash
# One GPU check: install the CUDA jax line from the README, run the `paper` preset (MJX physics,
# brax's device parallelism over every local GPU) for a bounded number of env steps, and print
# the GPU, env steps/s and the time to the first PPO update. Run from the repository root on a
# GPU machine:  bash bench/gpu_check.sh [STEPS]   (default 20 M env steps; ~minutes on an H100)
# Record what it prints, with the GPU's name, in bench/README.md ("GPU check").
set -euo pipefail
STEPS="${1:-20000000}"
python3 -m pip install -q -r requirements.txt
python3 -m pip install -q "jax[cuda12]==0.9.2"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
python3 - <<PY
import jax
print("jax", jax.__version__, "devices:", jax.devices())
assert jax.default_backend() == "gpu", "jax does not see a GPU"
PY
OUT="runs/gpu_check_$(date +%s)"
python3 -m husls_lib.train --preset paper --variant sl --out "$OUT" --steps "$STEPS" --backend mjx \
  --max-root-deviation 0.5 --root-weight 2 --max-site-deviation 0.15 --arm-motion 0.3
python3 - "$OUT" <<'PY'
import json, sys
from husls_lib.train import read_log
out = sys.argv[1]
meta = json.load(open(f"{out}/run.json"))
log = read_log(out)
sps = log["steps_per_s"][1:]  # the first row includes the compile
print(f"GPU check: {meta['final_step']} env steps in {meta['wall_time_s']} s; first update after "
      f"{meta['time_to_first_update_s']:.1f} s; median {sorted(sps)[len(sps) // 2]:.0f} env steps/s "
      f"after it; devices {meta['jax_devices']}")
PY
