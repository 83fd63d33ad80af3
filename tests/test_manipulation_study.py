"""The loco-manipulation study (husls_lib.manipulation_study): the walker as the unit, the command."""
import json

import numpy as np
import pytest

from husls_lib import commands as CM
from husls_lib import manipulation as MA
from husls_lib import manipulation_study as MS


def _fake_rows():
    rng = np.random.default_rng(0)
    rows = []
    for pol in ("a", "b", "c"):
        for ctl in ("locked", "ik"):
            for seed in range(4):
                rows.append({"policy": pol, "seed": seed, "task": "carry", "controller": ctl, "com_weight": 0.0,
                             **{m: float(rng.normal(10 if ctl == "locked" else 6)) for m in MS.SUMMARY_METRICS}})
    return rows


def test_the_summary_takes_the_walker_as_the_unit():
    summary = MS.summarize(_fake_rows())
    err = next(r for r in summary if (r["controller"], r["metric"]) == ("ik", "object_err_cm"))
    assert set(err["per_policy"]) == {"a", "b", "c"}
    assert err["vs_locked"]["policies"] == 3 and err["vs_locked"]["effect"] < 0
    assert err["vs_locked"]["smallest_p_sign_flip"] == pytest.approx(0.25)
    text = MS.format_summary(summary)
    assert "no exact test can give p below 0.25" in text and "| ik | 0 |" in text
    json.dumps(summary, allow_nan=True)  # plain data


def test_the_command_refuses_bad_input_and_repeats_itself():
    with pytest.raises(ValueError, match="must include 'locked'"):
        MS.ManipulationCommand(controllers=("ik",)).validated()
    with pytest.raises(ValueError, match="variant 'baseline'"):
        MS.ManipulationCommand(policies=("data/policies/baseline",)).validated()
    with pytest.raises(ValueError, match="unknown task"):
        MA.ManipConfig(task="juggle").validated()
    cmd = MS.ManipulationCommand(seeds=2, tasks=("carry",), com_weights=(10.0,))
    assert CM.parse_command(MS.ManipulationCommand, cmd.command()) == cmd
    with pytest.raises(ValueError, match="--seeds 0"):
        CM.check_bounds(MS.ManipulationCommand(seeds=0))
