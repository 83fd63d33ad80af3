"""The command line: ``python -m husls_lib.robot --help``."""
from __future__ import annotations

import argparse
from pathlib import Path

from husls_lib import constants as C
from husls_lib import paths as P
from husls_lib.robot import build_robot, dof_table, format_table, mass_table, solve_arm_pose


def main() -> None:
    """Solve the arm poses or print the DoF and mass tables."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.robot", description="husls_lib.robot utilities: "
                                     "arm-pose IK and the robot's tables (prints to stdout)",
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--solve-poses", action="store_true",
                        help="solve constants.ARM_POSE_TARGETS and print ARM_POSES")
    parser.add_argument("--table", action="store_true", help="print DoF and mass tables")
    parser.add_argument("--render", type=Path, default=None, metavar="PATH",
                        help="write the overview figure (views + arm poses) as PATH.png/.pdf (publish "
                             "it as figures/robot with `python -m husls_lib.ship figure PATH robot`)")
    from husls_lib.cli import run_main

    run_main(parser, lambda args: _main(parser, args))


def _main(parser, args) -> None:
    if args.render is not None:
        P.check_output(args.render.parent, flag="--render")
        from husls_lib.figures import robot_overview, save

        print("figure ->", ", ".join(str(p) for p in save(robot_overview(), args.render)))
    if not (args.solve_poses or args.table or args.render):
        parser.print_help()
        return
    if args.solve_poses:
        for name, target in C.ARM_POSE_TARGETS.items():
            q, err = solve_arm_pose(target)
            print(f"    {name!r}: ({', '.join(f'{v:.4f}' for v in q)}),  # err {err * 1000:.1f} mm")
    if args.table:
        robot = build_robot()
        print(format_table(dof_table(robot)))
        print()
        print(format_table(mass_table(robot)))


if __name__ == "__main__":
    main()
