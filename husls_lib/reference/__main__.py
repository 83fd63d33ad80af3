"""CLI: ``python -m husls_lib.reference generate [--out DIR] [--cycles N]`` and
``python -m husls_lib.reference report [FILE.json]`` (``--help`` for defaults)."""
import argparse
import dataclasses
import json
from pathlib import Path

from husls_lib import commands as CM
from husls_lib import paths as P
from husls_lib.cli import run_main
from husls_lib.figures import reference_cycle
from husls_lib.writes import save_figure
from husls_lib.reference.files import DATA_DIR, META_NAME, generate_reference_files
from husls_lib.reference.generator import GaitConfig
from husls_lib.reference.motion import Reference
from husls_lib.reference.validation import format_report


@dataclasses.dataclass(frozen=True)
class GenerateCommand:
    """``python -m husls_lib.reference generate`` (the CLI and the repeat line derive from it)."""
    out: str = CM.option(str(P.RUNS_DIR / "reference"), "output folder (publish with `python -m husls_lib.ship "
                         "reference OUT`)", path=True, always=True)
    cycles: int = CM.option(GaitConfig.n_cycles, "steady gait cycles to walk (>= 2)")
    replay_seconds: float = CM.option(10.0, "length of the PD replay check (s)")

    def validated(self) -> "GenerateCommand":
        if self.cycles < 2 or not (0 < self.replay_seconds < 1e4):
            raise ValueError(f"--cycles {self.cycles} must be >= 2 and --replay-seconds "
                             f"{self.replay_seconds} in (0, 1e4)")
        P.check_output(self.out)
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.reference generate", self)


@dataclasses.dataclass(frozen=True)
class PlotCommand:
    """``python -m husls_lib.reference plot`` (the CLI and the repeat line derive from it)."""
    cycle: str = CM.option(str(DATA_DIR / "h1_walk_cycle.npz"), "reference cycle (.npz)", path=True)
    out: str = CM.option(str(P.RUNS_DIR / "reference" / "reference_cycle"), "figure path without suffix (.png + "
                         ".pdf; publish with `python -m husls_lib.ship figure OUT reference_cycle`)", path=True,
                         always=True)

    def command(self) -> str:
        return CM.command("python -m husls_lib.reference plot", self)


def main() -> None:
    fmt = CM.HelpFormatter
    parser = argparse.ArgumentParser(prog="python -m husls_lib.reference", formatter_class=fmt,
                                     description="H1 walking reference: generate and validate")
    sub = parser.add_subparsers(dest="cmd", required=True)
    gen = sub.add_parser("generate", formatter_class=fmt, help="generate, validate and write the reference files")
    CM.add_arguments(gen, GenerateCommand)
    plot = sub.add_parser("plot", formatter_class=fmt, help="draw one gait cycle (joint angles, CoM sway)")
    CM.add_arguments(plot, PlotCommand)
    rep = sub.add_parser("report", formatter_class=fmt, help="print the validation report of a generated reference")
    rep.add_argument("file", type=Path, nargs="?", default=DATA_DIR / META_NAME)

    run_main(parser, _main)


def _main(args) -> None:
    if args.cmd == "generate":
        cmd = CM.from_args(GenerateCommand, args).validated()
        cfg = dataclasses.replace(GaitConfig(), n_cycles=cmd.cycles)
        generate_reference_files(cmd.out, cfg, replay_seconds=cmd.replay_seconds)
        print(f"wrote {cmd.out}")
    elif args.cmd == "plot":

        cmd = CM.from_args(PlotCommand, args)
        P.check_output(Path(cmd.out).parent)
        cycle = Reference.load(cmd.cycle)
        print("figure ->", ", ".join(str(p) for p in save_figure(reference_cycle(cycle), cmd.out)))
    else:
        if not args.file.is_file():
            raise FileNotFoundError(f"{args.file} not found; run `python -m husls_lib.reference generate`")
        print(format_report(json.loads(args.file.read_text())["validation"]))


if __name__ == "__main__":
    main()
