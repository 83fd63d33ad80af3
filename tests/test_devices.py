"""Several jax devices (XLA's host-platform device count, as on a multi-GPU host): the MJX
backend trains across them through brax's own pmap; the native backend refuses with a clear
error; a checkpoint made on two devices loads on one."""
import json
import os
import subprocess
import sys

import jax
import numpy as np
import pytest


from husls_lib import policy_files as PF

CODE = """
import json, sys
import jax
from husls_lib import train as T
assert jax.local_device_count() == 2, jax.devices()
try:
    T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(sys.argv[1] + "/native")), progress=False)
    print(json.dumps({"native": "trained"}))
except ValueError as err:
    native = str(err)
meta = T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(sys.argv[1] + "/mjx"), backend="mjx", steps=2048), progress=False)
print(json.dumps({"native": native, "devices": meta["jax_devices"], "final_step": meta["final_step"]}))
"""


def test_two_devices_mjx_trains_native_refuses(tmp_path):
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2", HUSLS_FAST="1")
    r = subprocess.run([sys.executable, "-c", CODE, str(tmp_path)], capture_output=True, text=True,
                       env=env, timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert "native backend runs on one jax device" in out["native"]
    assert len(out["devices"]) == 2 and out["final_step"] >= 2048
    assert jax.local_device_count() == 1
    policy = PF.load_policy(tmp_path / "mjx")
    assert np.isfinite(np.asarray(policy(jax.numpy.zeros(59)))).all()
