"""The study's cells and the walking bar's conditions, one table each, in one light module
(no physics imports): the scenario runner (:mod:`husls_lib.scenarios`), the evaluation
(:mod:`husls_lib.evaluate`), the figures' labels and colours, docs/methods.md's cell table and
notebook 05 all read these rows.
"""
from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One cell of the study."""

    variant: str            # "baseline" (H1 alone) or "sl"
    pose: str               # SL arm pose (constants.POSE_NAMES); the balancer's base pose when on
    policy: str             # shipped policy folder under data/policies
    balancer: bool          # the high-level balancer drives the arms (ScenarioConfig.balance)
    sl_mass: float          # kg, backpack-system mass (0: no SLs)
    thesis: str | None      # the thesis's name for this cell (None: a control cell we add)
    label: str              # plot label (the thesis's name in brackets)
    colour: str             # plot colour (matplotlib name)


SCENARIO_TABLE: dict[str, Scenario] = {
    "baseline": Scenario("baseline", "neutral", "baseline", False, 0.0, "baseline", "Baseline walking", "tab:blue"),
    "static_reach": Scenario("sl", "static_reach", "curriculum", False, 25.0, "static",
                             "Reach, balancer off (static)", "tab:red"),
    "static_reach_balanced": Scenario("sl", "static_reach", "curriculum", True, 25.0, None,
                                      "Reach, balancer on", "tab:orange"),
    "neutral": Scenario("sl", "neutral", "curriculum", False, 25.0, None, "Neutral, balancer off", "tab:purple"),
    "neutral_balanced": Scenario("sl", "neutral", "curriculum", True, 25.0, "dynamic",
                                 "Neutral, balancer on (dynamic)", "tab:green"),
}
SCENARIOS: tuple[str, ...] = tuple(SCENARIO_TABLE)
THESIS_SCENARIOS: dict[str, str] = {s.thesis: k for k, s in SCENARIO_TABLE.items() if s.thesis}
THESIS_NAMES = {"baseline": "baseline walking", "static": "static payload", "dynamic": "dynamic balancing"}
POSE_NAMES = {"neutral": "neutral", "static_reach": "forward reach"}


def get_scenario(name: str) -> Scenario:
    """The table row of ``name``; ``ValueError`` naming the allowed names (the thesis's
    ``static``/``dynamic`` are cells ``static_reach``/``neutral_balanced``)."""
    if name not in SCENARIO_TABLE:
        hint = f" (the thesis's {name!r} is {THESIS_SCENARIOS[name]!r})" if name in THESIS_SCENARIOS else ""
        raise ValueError(f"unknown scenario {name!r}{hint}; allowed: {list(SCENARIOS)}")
    return SCENARIO_TABLE[name]


def scenario_markdown() -> str:
    """:data:`SCENARIO_TABLE` as a markdown table (docs/methods.md holds this text; a test checks it)."""
    rows = ["| cell | SLs | pose | balancer | thesis name |", "|---|---|---|---|---|"]
    for name, s in SCENARIO_TABLE.items():
        sls = f"none ({s.policy} policy)" if s.variant == "baseline" else f"{s.sl_mass:g} kg ({s.policy} policy)"
        pose = "—" if s.variant == "baseline" else POSE_NAMES.get(s.pose, s.pose)
        bal = "—" if s.variant == "baseline" else ("on" if s.balancer else "off")
        rows.append(f"| `{name}` | {sls} | {pose} | {bal} | {THESIS_NAMES.get(s.thesis, '—')} |")
    return "\n".join(rows)


@dataclasses.dataclass(frozen=True)
class BarCondition:
    """One condition of the walking bar: a scenario cell's robot and pose, and what the arms do."""

    cell: str               # the scenario cell whose variant and pose it uses (SCENARIO_TABLE)
    arms: object            # None (held), "random" / "corner" / "corner_gen3" / "gen3_feasible" / "reach"
                            # (EvalConfig.arm_motion / arm_corner / arm_corner_gen3 / arm_gen3_feasible /
                            # arm_reach),
                            # "push" (held, EvalConfig.push) or a balancer gain factor (float)
    label: str              # what the condition is, in words
    envelope: bool = False  # judged on survival only (EvalConfig.envelope_survival_bar)
    stress: bool = False    # outside the bar: run by name (a documented stress test), judged on nothing

    @property
    def variant(self) -> str:
        return SCENARIO_TABLE[self.cell].variant

    @property
    def pose(self) -> str:
        return SCENARIO_TABLE[self.cell].pose


BAR_CONDITIONS: dict[str, BarCondition] = {
    "baseline": BarCondition("baseline", None, "unladen walking"),
    "static_reach": BarCondition("static_reach", None, "SLs held in the forward-reaching pose"),
    "neutral": BarCondition("neutral", None, "SLs held in the neutral pose"),
    "random_arms": BarCondition("neutral", "random", "SL joints swinging randomly, up to 0.3 rad"),
    "balancer": BarCondition("neutral_balanced", 1.0, "the balancer in the loop"),
    "balancer_4x": BarCondition("neutral_balanced", 4.0, "the balancer at 4x its gain"),
    "arm_corner": BarCondition("neutral", "corner", "every SL joint swinging at 0.5 rad, 0.5-3 Hz (up to 7.7x "
                               "Gen3's speed: a stress test outside the bar)", stress=True),
    "arm_corner_gen3": BarCondition("neutral", "corner_gen3", "every SL joint swinging at 0.5 rad, 0.2-0.39 Hz, "
                                    "as commanded: within Gen3's speed once moving, but a sine started at a random "
                                    "phase jumps at t = 0 (a stress test outside the bar; arm_gen3_feasible is "
                                    "the motion the hardware can make)", stress=True),
    "arm_gen3_feasible": BarCondition("neutral", "gen3_feasible", "the same sines through the feasibility filter "
                                      "(ramped in from the pose, within Gen3's speeds: husls_lib.feasible)",
                                      envelope=True),
    "reach_return": BarCondition("neutral", "reach", "one arm reaching to a task pose and back (min-jerk, "
                                 "held 1 s, within Gen3's speeds, filtered): pick-like", envelope=True),
    "push_lateral": BarCondition("neutral", "push", "a 60 N s lateral pelvis push", envelope=True),
}
