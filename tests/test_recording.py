"""husls_lib.recording (the result-file format) and the trial schemes of husls_lib.scenarios: a file
reads back as a fresh run rounded the same way; the distinct scheme makes every trial new; the
shipped study's cells hold no two identical trials."""
import zipfile

import numpy as np
import pytest

from husls_lib import paths as P
from husls_lib import recording as R
from husls_lib import scenarios as S
from husls_lib import feasible as FE
from husls_lib import task as TK



@pytest.fixture(scope="module")
def runs():
    """The same cell and seeds (26 and 0 draw the same frame) in both schemes; seed 40 starts a new block."""
    seeds = (0, 26, 40)
    return {scheme: S.run_scenario("neutral_balanced", lambda obs: np.zeros(11),
                                   S.ScenarioConfig(duration=0.2, seeds=seeds, trial_scheme=scheme), progress=False)
            for scheme in TK.TRIAL_SCHEMES}


def test_draw_copies_trials_and_distinct_does_not(runs):
    assert TK.start_frame(0, 40) == TK.start_frame(26, 40)  # the draw scheme's known copy
    assert R.identical_trials(runs["draw"]) == [(0, 1)]
    assert R.identical_trials(runs["distinct"]) == []
    # distinct: each block of 40 seeds is a permutation of the frames; the offsets are within the stated sizes
    for block in (0, 1):
        frames = [TK.start_frame(s, 40, "distinct") for s in range(40 * block, 40 * block + 40)]
        assert sorted(frames) == list(range(40))
    dq, dv = TK.start_perturbation(7, 11)
    assert np.abs(dq).max() <= TK.START_PERTURBATION[0] and np.abs(dv).max() <= TK.START_PERTURBATION[1]
    assert not np.array_equal(TK.start_perturbation(7, 11)[0], TK.start_perturbation(8, 11)[0])
    assert runs["distinct"]["meta"]["trial_scheme"] == "distinct" and runs["draw"]["meta"]["trial_scheme"] == "draw"


def test_a_file_reads_back_as_the_run_rounded_and_its_views_rebuilt(tmp_path, runs):
    res = runs["distinct"]
    path = R.save_results(res, tmp_path / "cell.npz", policy="zero")
    back, stored = R.load_results(path), R.as_stored(res)
    for k, v in stored.items():
        if k != "meta":
            assert back[k].dtype == v.dtype and np.array_equal(back[k], v, equal_nan=True), k
    # the views are the columns they come from, and the rounding is float32's
    np.testing.assert_array_equal(back["sl_q"], back["qpos"][..., res["meta"]["qpos_arm"]])
    np.testing.assert_array_equal(back["base_quat"], back["qpos"][..., 3:7])
    assert np.nanmax(np.abs(back["com"] - res["com"])) < 1e-6 and back["com"].dtype == np.float64
    assert "qvel" not in back and back["meta"]["format"] == R.FORMAT
    with zipfile.ZipFile(path) as zf:  # what the file holds: LZMA members, no view stored twice
        names = {i.filename for i in zf.infolist()}
        assert all(i.compress_type == zipfile.ZIP_LZMA for i in zf.infolist())
    assert not {f"{k}.npy" for k in R.DERIVED} & names and "qpos.npy" in names
    with np.load(path, allow_pickle=False) as z:  # a plain npz to numpy
        assert z["com"].dtype == np.float32


def test_a_baseline_file_rebuilds_its_empty_arm_columns(tmp_path):
    res = S.run_scenario("baseline", lambda obs: np.zeros(11), S.ScenarioConfig(duration=0.1, seeds=(0,)),
                         progress=False)
    back = R.load_results(R.save_results(res, tmp_path / "b.npz"))
    assert back["sl_q"].shape == res["sl_q"].shape and np.isnan(back["sl_q"]).all() and np.isnan(back["sl_tau"]).all()


def test_bad_schemes_are_refused():
    with pytest.raises(ValueError, match="trial_scheme 'census'.*allowed"):
        S.ScenarioConfig(trial_scheme="census").validated()


def test_a_corrupt_file_is_one_error(tmp_path, runs):
    path = R.save_results(runs["distinct"], tmp_path / "c.npz")
    raw = bytearray(path.read_bytes())
    mid = len(raw) // 2
    raw[mid:mid + 64] = bytes(64)
    path.write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="unreadable|lacks"):
        R.load_results(path)


SHIPPED = sorted(P.RESULTS_DIR.glob("*.npz"))


def test_the_study_ships_its_cells():
    from husls_lib import reproduce as RP
    from husls_lib import study as ST

    want = ({f"{c}.npz" for c in S.SCENARIOS} | {RP.mass_file(c, m) for m in ST.MASS_LEVELS for c in ST.MASS_CELLS}
            | {RP.controller_file(c) for c in ST.STUDY_CONTROLLERS})
    assert {p.name for p in SHIPPED} == want


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_no_shipped_cell_holds_two_identical_trials(path):
    res = R.load_results(path)
    assert res["meta"].get("trial_scheme") == "distinct" and res["meta"].get("format") == R.FORMAT
    assert R.identical_trials(res) == [], f"{path.name}: copies"
    assert len(set(res["start_frame"].tolist())) == len(res["start_frame"])  # 30 seeds < 40: no frame twice
    for k in FE.LIMIT_FIELDS:  # the hardware-limit report the current code writes
        assert k in res and res[k].shape[0] == len(res["meta"]["seeds"])
