"""husls_lib.scenario_table: the cells and bar conditions are one table each, read everywhere."""
from pathlib import Path

import pytest

from husls_lib import figures as F
from husls_lib import scenario_table as ST
from husls_lib import walking_bar as WB
from husls_lib import scenarios as S


def test_the_cell_table_drives_the_runner_the_figures_and_the_docs():
    assert S.SCENARIO_TABLE is ST.SCENARIO_TABLE and S.get_scenario("neutral") is ST.SCENARIO_TABLE["neutral"]
    assert F.LABELS == {k: s.label for k, s in ST.SCENARIO_TABLE.items()}
    assert F.COLOURS == {k: s.colour for k, s in ST.SCENARIO_TABLE.items()}
    assert len(set(F.COLOURS.values())) == len(F.COLOURS)  # one colour per cell
    methods = (Path(__file__).parents[1] / "docs" / "methods.md").read_text()
    assert ST.scenario_markdown() in methods  # the docs' table is the generated one
    assert ST.THESIS_SCENARIOS == {"baseline": "baseline", "static": "static_reach", "dynamic": "neutral_balanced"}
    with pytest.raises(ValueError, match="'dynamic' is 'neutral_balanced'"):
        ST.get_scenario("dynamic")


def test_bar_conditions_are_rows_on_the_cells():
    for name, c in ST.BAR_CONDITIONS.items():
        assert c.cell in ST.SCENARIO_TABLE and WB.condition_spec(name) == (c.variant, c.pose, c.arms)
    assert WB.ENVELOPE == ("arm_gen3_feasible", "reach_return", "push_lateral")  # motions the hardware can make
    assert set(WB.STRESS) == {"arm_corner", "arm_corner_gen3"}
    assert not set(WB.STRESS) & set(WB.conditions_for("sl"))
    assert WB.condition_spec("balancer") == ("sl", "neutral", 1.0)
    assert set(WB.conditions_for("sl")) | {"baseline", *WB.STRESS} == set(ST.BAR_CONDITIONS)
    assert WB.bar_condition_names("sl", ["arm_corner"]) == ["arm_corner"]  # by name
