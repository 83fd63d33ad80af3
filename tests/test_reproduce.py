"""husls_lib.reproduce: results table and figures from synthetic recordings; clear errors."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from husls_lib import reproduce as RP  # noqa: E402
from test_figures import synthetic_result  # noqa: E402


@pytest.fixture(scope="module")
def results():
    return {"baseline": synthetic_result("baseline", seeds=4),
            "static": synthetic_result("static", seeds=4, wobble=0.02, grf_phase=-0.6, seed=1),
            "dynamic": synthetic_result("dynamic", seeds=4, wobble=0.003, grf_phase=-0.95, seed=2)}


def test_table_has_every_metric_and_the_thesis_numbers(results, tmp_path):
    rows = RP.results_table(results)
    metrics = {r["metric"] for r in rows}
    assert {"DTW of CoM path to baseline (sum, m)", "GCSM (m, all cycles)",
            "GRF orientation error (deg, per trial)", "trials that fell"} <= metrics
    dtw = {r["scenario"]: r for r in rows if r["metric"].startswith("DTW of")}
    assert dtw["static"]["thesis"] == 123.71 and dtw["dynamic"]["thesis"] == 65.54
    assert dtw["static"]["median"] > dtw["dynamic"]["median"] > 0  # more wobble, larger DTW
    assert dtw["dynamic"]["verdict"].startswith("agrees (significant)")
    grf = {r["scenario"]: r for r in rows if r["metric"].startswith("GRF")}
    assert grf["static"]["median"] > grf["dynamic"]["median"]
    assert grf["static"]["ci_low"] <= grf["static"]["median"] <= grf["static"]["ci_high"]
    md, csv_path = RP.write_table(rows, tmp_path, note="synthetic")
    text = md.read_text()
    assert "| DTW of CoM path to baseline (sum, m) | static |" in text and "synthetic" in text
    assert len(csv_path.read_text().splitlines()) == len(rows) + 1


def test_verdict_says_when_a_claim_is_not_supported():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1.0, 0.1, 20), rng.normal(2.0, 0.1, 20)
    assert RP._verdict(a, b, True, 0.05)[0] == "agrees (significant)"
    assert RP._verdict(b, a, True, 0.05)[0] == "differs (significant)"
    assert RP._verdict(a, a + 0.001, True, 0.05)[0] == "same direction, not significant"
    assert RP._verdict(a[:1], b, True, 0.05)[0] == "too few samples"


def test_figures_from_results(results, tmp_path):
    made = RP.make_figures(results, tmp_path, policies_dir=tmp_path / "no_policies")
    names = {p.stem for p in made}
    assert names == {"com_trajectories", "com_cos_distance_time", "stability_analysis",
                     "grf_phase_plane", "sl_joint_angles", "torque_demand"}
    assert all(p.stat().st_size > 1000 for p in made)


def test_missing_scenarios_and_policies_raise(results, tmp_path):
    with pytest.raises(ValueError, match="lack scenarios"):
        RP.results_table({"baseline": results["baseline"]})
    with pytest.raises(FileNotFoundError, match="husls_lib.train"):
        RP.reproduce(RP.ReproduceConfig(seeds=1, duration=0.1), tmp_path / "r", tmp_path / "f",
                     policies_dir=tmp_path / "none", progress=False)
