"""husls_lib.commands: every command's config gives its CLI, and its repeat line parses back to it."""
import argparse
import dataclasses

import pytest

from husls_lib import commands as CM
from husls_lib import coursework as CW
from husls_lib import evaluate as EV
from husls_lib import export as EX
from husls_lib import push as PU
from husls_lib import reproduce as RP
from husls_lib import scenarios as S
from husls_lib import train as T
from husls_lib import view as VW
from husls_lib.reference import __main__ as REF
from husls_lib.robot import __main__ as ROB

# one non-default config per command (every kind of field: paths, tuples, switches, numbers)
EXAMPLES = {
    "train": T.RunConfig(out="runs/x", layers=(64, 32), arm_motion=0.5, arm_corner=0.2, push_impulse=80.0,
                         curriculum_stage=5, arm_motion_from_stage=1, bar_every=2_000_000, bar_episodes=4,
                         resume=True),
    "scenarios": S.ScenariosCommand(seeds=4, duration=3.5, scenarios=("neutral",), controller="qp",
                                    hardware_limits=True, workers=1, ray=True, ray_address="auto", out="runs/r"),
    "evaluate": EV.EvaluateCommand(policy="data/policies/curriculum", episodes=12, duration=4.0,
                                   conditions=("neutral", "push_lateral"), no_video=True, balancer="sagittal",
                                   balancer_gain=0.2, out="runs/eval/x"),
    "reproduce": RP.ReproduceConfig(seeds=6, duration=3.0, masses=(30.0,), push=True, push_seeds=4,
                                    controllers=("momentum", "qp"), policy_sets=("runs/sets/a", "runs/sets/b"),
                                    out="runs/r", figures="runs/f", workers=1),
    "push": PU.PushCommand(impulses=(0.0, 50.0), seeds=3, controllers=("off", "momentum"),
                           directions=("y+", "y-"), out="runs/p"),
    "export": EX.ExportCommand(policy="data/policies/baseline", out="runs/bundles/b"),
    "view": VW.ViewCommand(policy="data/policies/curriculum", scenario="neutral_balanced", headless=True,
                           seconds=1.5, record=("C",), controller="momentum", out="runs/view/x.npz"),
    "robot": ROB.RobotCommand(table=True, backpack="four_arms", render="runs/robot/overview"),
    "coursework": CW.CourseworkCommand(action="grade", assignment="hw1_methods",
                                       submissions=("runs/cw/alice.ipynb", "runs/cw/bob.ipynb"), out="runs/cw"),
    "reference generate": REF.GenerateCommand(out="runs/ref", cycles=3, replay_seconds=2.5),
    "reference plot": REF.PlotCommand(out="runs/ref/cycle"),
}


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_repeat_line_parses_back_to_its_config(name):
    cfg = EXAMPLES[name]
    line = cfg.command()
    assert line.startswith(f"python -m husls_lib.{name}")
    back = CM.parse_command(type(cfg), line, prog_words=2 + len(name.split()))
    assert back == cfg, (line, back)
    default_fields = {f.name for f in dataclasses.fields(cfg) if getattr(cfg, f.name) == f.default}
    for f in CM.cli_fields(type(cfg)):  # defaults are left out of the line, except the always-written
        if f.name in default_fields and not f.metadata["always"]:
            assert f"--{f.name.replace('_', '-')} " not in line + " ", (name, f.name)


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_cli_option_is_a_config_field(name):
    parser = argparse.ArgumentParser()
    CM.add_arguments(parser, type(EXAMPLES[name]))
    assert {a.dest for a in parser._actions} - {"help"} == {f.name for f in CM.cli_fields(type(EXAMPLES[name]))}


def test_floats_and_paths_keep_one_spelling():
    assert CM._fmt(21258240.0) == "21258240" and CM._fmt(0.1) == "0.1" and CM._fmt(1e-7) == "1e-07"
    cmd = S.ScenariosCommand(out=str(S.RUNS_RESULTS_DIR), workers=1)
    assert CM.parse_command(S.ScenariosCommand, cmd.command()) == cmd  # written relative, read as the default
