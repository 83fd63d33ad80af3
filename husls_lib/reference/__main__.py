"""CLI: ``python -m husls_lib.reference generate [--out DIR] [--cycles N]`` and
``python -m husls_lib.reference report [FILE.json]`` (``--help`` for defaults)."""
import argparse
import dataclasses
import json
from pathlib import Path

from husls_lib import paths as P
from husls_lib.reference.files import DATA_DIR, META_NAME, generate_reference_files
from husls_lib.reference.generator import GaitConfig
from husls_lib.reference.validation import format_report


def main() -> None:
    fmt = argparse.ArgumentDefaultsHelpFormatter
    parser = argparse.ArgumentParser(prog="python -m husls_lib.reference", formatter_class=fmt,
                                     description="H1 walking reference: generate and validate")
    sub = parser.add_subparsers(dest="cmd", required=True)
    gen = sub.add_parser("generate", formatter_class=fmt, help="generate, validate and write the reference files")
    gen.add_argument("--out", type=Path, default=P.RUNS_DIR / "reference",
                     help="output folder (publish with `python -m husls_lib.ship reference OUT`)")
    gen.add_argument("--cycles", type=int, default=GaitConfig.n_cycles,
                     help="steady gait cycles to walk (>= 2)")
    gen.add_argument("--replay-seconds", type=float, default=10.0,
                     help="length of the PD replay check (s)")
    plot = sub.add_parser("plot", formatter_class=fmt, help="draw one gait cycle (joint angles, CoM sway)")
    plot.add_argument("--cycle", type=Path, default=DATA_DIR / "h1_walk_cycle.npz", help="reference cycle (.npz)")
    plot.add_argument("--out", type=Path, default=P.RUNS_DIR / "reference" / "reference_cycle",
                      help="figure path without suffix (.png + .pdf; publish with `python -m husls_lib.ship "
                           "figure OUT reference_cycle`)")
    rep = sub.add_parser("report", formatter_class=fmt, help="print the validation report of a generated reference")
    rep.add_argument("file", type=Path, nargs="?", default=DATA_DIR / META_NAME)
    from husls_lib.cli import run_main

    run_main(parser, _main)


def _main(args) -> None:
    if args.cmd == "generate":
        if args.cycles < 2 or not (args.replay_seconds > 0 and args.replay_seconds < 1e4):
            raise ValueError(f"--cycles {args.cycles} must be >= 2 and --replay-seconds "
                             f"{args.replay_seconds} in (0, 1e4)")
        P.check_output(args.out)
        cfg = dataclasses.replace(GaitConfig(), n_cycles=args.cycles)
        generate_reference_files(args.out, cfg, replay_seconds=args.replay_seconds)
        print(f"wrote {args.out}")
    elif args.cmd == "plot":
        from husls_lib.figures import reference_cycle, save
        from husls_lib.reference.motion import Reference

        P.check_output(args.out.parent)
        cycle = Reference.load(args.cycle)
        print("figure ->", ", ".join(str(p) for p in save(reference_cycle(cycle), args.out)))
    else:
        if not args.file.is_file():
            raise FileNotFoundError(f"{args.file} not found; run `python -m husls_lib.reference generate`")
        print(format_report(json.loads(args.file.read_text())["validation"]))


if __name__ == "__main__":
    main()
