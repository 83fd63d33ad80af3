"""The command line: ``python -m husls_lib.robot --help``."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from husls_lib import commands as CM
from husls_lib import constants as C
from husls_lib import paths as P
from husls_lib.backpack import BACKPACKS
from husls_lib.cli import run_main
from husls_lib.robot import build_robot, dof_table, format_table, mass_table, solve_arm_pose
from husls_lib.robot.rendering import overview_figure
from husls_lib.writes import save_figure


@dataclasses.dataclass(frozen=True)
class RobotCommand:
    """Everything ``python -m husls_lib.robot`` takes (the CLI and the repeat line derive from it)."""

    solve_poses: bool = CM.option(False, "solve constants.ARM_POSE_TARGETS and print ARM_POSES")
    table: bool = CM.option(False, "print DoF and mass tables")
    backpack: str = CM.option("two_arms", "the backpack of --table (husls_lib.backpack: the thesis's two arms, "
                              "or four_arms)", choices=list(BACKPACKS))
    render: str | None = CM.option(None, "write the overview figure (views + arm poses) as PATH.png/.pdf (publish "
                                   "it as figures/robot with `python -m husls_lib.ship figure PATH robot`)",
                                   path=True, metavar="PATH")

    def command(self) -> str:
        return CM.command("python -m husls_lib.robot", self)


def main() -> None:
    """Solve the arm poses or print the DoF and mass tables."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.robot", description="husls_lib.robot utilities: "
                                     "arm-pose IK and the robot's tables (prints to stdout)",
                                     formatter_class=CM.HelpFormatter)
    CM.add_arguments(parser, RobotCommand)
    run_main(parser, lambda args: _main(parser, CM.from_args(RobotCommand, args)))


def _main(parser, args) -> None:
    if args.render is not None:
        P.check_output(Path(args.render).parent, flag="--render")
        print("figure ->", ", ".join(str(p) for p in save_figure(overview_figure(), args.render)))
    if not (args.solve_poses or args.table or args.render):
        parser.print_help()
        return
    if args.solve_poses:
        for name, target in C.ARM_POSE_TARGETS.items():
            q, err = solve_arm_pose(target)
            print(f"    {name!r}: ({', '.join(f'{v:.4f}' for v in q)}),  # err {err * 1000:.1f} mm")
    if args.table:
        robot = build_robot(backpack=args.backpack)
        print(format_table(dof_table(robot)))
        print()
        print(format_table(mass_table(robot)))


if __name__ == "__main__":
    main()
