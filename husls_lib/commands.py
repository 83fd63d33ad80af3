"""One pattern for every command: a frozen config dataclass whose fields *are* the CLI.

A field made with :func:`option` carries its ``--help`` line and argparse settings; from the
class, :func:`add_arguments` builds the parser, :func:`from_args` the config of parsed options,
and :func:`command` the line that repeats a config (defaults left out, paths relative to the
repository). ``python -m husls_lib.X`` parses, validates the config, then works::

    @dataclasses.dataclass(frozen=True)
    class PushCommand:
        impulses: tuple = option((0.0, 30.0), "N s levels", type=float)
"""
from __future__ import annotations

import argparse
import dataclasses
import typing
from pathlib import Path

from husls_lib import paths as P
from husls_lib.cli import run_main


def option(default, help: str, cli: bool = True, path: bool = False, always: bool = False,
           low=None, high=None, **argparse_kw):
    """A config field: its default, its ``--help`` line, ``path`` (written repo-relative in the
    repeat line), ``always`` (written even at its default), the range a value can take without
    being a mistake (``low`` <= value <= ``high``, inclusive; stated once here, checked by
    :func:`check_bounds`) and extra argparse settings; ``cli=False`` keeps it out of the CLI (set from code)."""
    return dataclasses.field(default=default, metadata={"help": help, "cli": cli, "path": path, "always": always,
                                                        "low": low, "high": high, "argparse": argparse_kw})


def check_bounds(cfg):
    """``cfg`` if every field declared with a range (:func:`option`'s ``low`` / ``high``) or
    ``choices`` lies in it, every ``int`` field is integral and every path field is valid UTF-8;
    else one ``ValueError`` naming every refusal at once."""
    bad = []
    for f in dataclasses.fields(cfg):
        v, lo, hi = getattr(cfg, f.name), f.metadata.get("low"), f.metadata.get("high")
        values = v if isinstance(v, (tuple, list)) else (v,)
        for x in values:
            if isinstance(x, (int, float)) and not isinstance(x, bool) and (
                    (lo is not None and not x >= lo) or (hi is not None and not x <= hi)):
                bad.append(f"{_flag(f.name)} {x!r} (allowed {'' if lo is None else lo}..{'' if hi is None else hi})")
            elif f.type in ("int", int) and isinstance(x, float) and not x.is_integer():
                bad.append(f"{_flag(f.name)} {x!r} (an integer)")
            choices = f.metadata.get("argparse", {}).get("choices")
            if choices is not None and x is not None and x not in choices:
                bad.append(f"{_flag(f.name)} {x!r} (allowed: {list(choices)})")
            if f.metadata.get("path") and isinstance(x, str):
                try:
                    x.encode("utf-8")
                except UnicodeEncodeError:
                    bad.append(f"{_flag(f.name)} {x.encode('utf-8', 'surrogateescape')!r} (not valid UTF-8)")
    if bad:
        raise ValueError("refused: " + "; ".join(bad))
    return cfg


def cli_fields(cls) -> list:
    """The CLI fields of config class ``cls``."""
    return [f for f in dataclasses.fields(cls) if f.metadata.get("cli", False)]


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_arguments(parser: argparse.ArgumentParser, cls) -> None:
    """One ``--option`` per CLI field of ``cls`` (type from the annotation, default, help, choices);
    ``bool`` fields are switches, ``tuple`` fields take one or more values."""
    hints = typing.get_type_hints(cls)
    for f in cli_fields(cls):
        bounds = (f.metadata.get("low"), f.metadata.get("high"))
        rng = "" if bounds == (None, None) else f" [{'' if bounds[0] is None else bounds[0]}..{'' if bounds[1] is None else bounds[1]}]"
        kw = dict(f.metadata["argparse"], help=f.metadata["help"] + rng)
        hint = hints[f.name]
        if hint is bool:
            kw["action"] = "store_true"
        else:
            base = next((t for t in typing.get_args(hint) or (hint,) if t is not type(None)), str)
            if base is tuple:
                kw.setdefault("nargs", "+")
                kw.setdefault("type", str)
            else:
                kw.setdefault("type", base)
            kw.setdefault("default", f.default)
        parser.add_argument(_flag(f.name), **kw)


def from_args(cls, args: argparse.Namespace, **code_fields):
    """The ``cls`` config of parsed :func:`add_arguments` options (lists become tuples, paths
    strings), plus ``code_fields`` for the non-CLI fields."""
    kw = {}
    for f in cli_fields(cls):
        v = getattr(args, f.name)
        if isinstance(v, list):
            v = tuple(v)
        elif isinstance(v, Path):
            v = str(v)
        if (f.metadata["path"] and isinstance(v, str) and isinstance(f.default, str)
                and _same_path(v, f.default)):
            v = f.default  # one spelling per path: a relative spelling of the default is the default
        kw[f.name] = v
    return check_bounds(cls(**kw, **code_fields))


def _same_path(a, b) -> bool:
    return Path(a).resolve() == Path(b).resolve()


def command(prog: str, cfg) -> str:
    """The command line that repeats ``cfg`` (``prog`` + its non-default CLI fields)."""
    out = prog
    for f in cli_fields(type(cfg)):
        v = getattr(cfg, f.name)
        if v == f.default and not f.metadata["always"]:
            continue
        if v is None or v is False:
            continue
        if f.metadata["path"]:  # one path or several
            v = tuple(P.repo_relative(x) for x in v) if isinstance(v, (tuple, list)) else P.repo_relative(v)
        flag = _flag(f.name)
        if v is True:
            out += f" {flag}"
        elif isinstance(v, (tuple, list)):
            out += f" {flag} " + " ".join(_fmt(x) for x in v)
        else:
            out += f" {flag} {_fmt(v)}"
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)
    return str(v)


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """``--help`` with each option's default, stated once: an option whose help already says what
    its default means ("(None: ...)", "default ...") gets no second "(default: ...)"; epilogs as written."""
    def _get_help_string(self, action):
        text = action.help or ""
        if "(None:" in text or "default" in text.lower():
            return text
        return super()._get_help_string(action)


def summary(doc: str | None) -> str:
    """A module docstring's first paragraph on one line (a command's ``--help`` description)."""
    first = (doc or "").strip().split("\n\n")[0]
    return " ".join(line.strip() for line in first.splitlines())


def details(doc: str | None) -> str:
    """A module docstring without its first paragraph (a command's ``--help`` epilog)."""
    parts = (doc or "").strip().split("\n\n", 1)
    return parts[1] if len(parts) > 1 else ""


def run_cli(prog: str, cls, work, description: str, formatter_class=HelpFormatter,
            epilog: str | None = None) -> None:
    """A command's ``main()``: the parser of ``cls``, then ``work(config)`` with one-line errors
    (:func:`husls_lib.cli.run_main`)."""
    parser = argparse.ArgumentParser(prog=prog, description=description, formatter_class=formatter_class,
                                     epilog=epilog)
    add_arguments(parser, cls)
    run_main(parser, lambda args: work(from_args(cls, args)))


def parse_command(cls, line: str, prog_words: int = 3):
    """The config a :func:`command` line gives back (for round-trip tests): ``line``'s options
    after its first ``prog_words`` words, parsed by the parser of ``cls``."""
    parser = argparse.ArgumentParser()
    add_arguments(parser, cls)
    return from_args(cls, parser.parse_args(line.split()[prog_words:]))
