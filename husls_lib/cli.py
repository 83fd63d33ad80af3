"""What every command line shares: one-line errors for the package's own refusals.

``run_main(parser, act)`` parses the arguments and calls ``act(args)``. A ``ValueError``,
``FileNotFoundError`` or other ``OSError`` that husls_lib raised on purpose (its innermost frame
is in the package) becomes one line, ``<prog>: error: <message>``, exit status 2, as argparse's
own refusals; anything else keeps its traceback (a bug should show where it is).
``HUSLS_TRACEBACK=1`` shows the traceback of every error. Ctrl-C exits with status 130; SIGTERM
(``kill``, a job scheduler's stop) raises :class:`Terminated`, a ``KeyboardInterrupt``, so a command
ends the way Ctrl-C ends it (``train`` records "interrupted"), with status 143.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import traceback
from pathlib import Path

from husls_lib import paths as P

PACKAGE_DIR = P.PACKAGE_DIR
REFUSALS = (ValueError, OSError)  # FileNotFoundError is an OSError


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, so that it unwinds as Ctrl-C does."""


def _raise_terminated(signum, frame):
    raise Terminated(f"signal {signum}")


def raised_by_package(err: BaseException) -> bool:
    """True if the innermost frame of ``err``'s traceback is a husls_lib source file."""
    frames = traceback.extract_tb(err.__traceback__)
    return bool(frames) and Path(frames[-1].filename).resolve().is_relative_to(PACKAGE_DIR)


def one_line(err: BaseException) -> str:
    """The error's message on one line (a multi-line message keeps its first line + a count)."""
    lines = str(err).strip().splitlines() or [type(err).__name__]
    return lines[0] + (f" (+{len(lines) - 1} more lines)" if len(lines) > 1 else "")


def run_main(parser, act, argv=None) -> None:
    """Parse ``argv`` (default ``sys.argv[1:]``) with ``parser`` and run ``act(args)``, turning
    the package's refusals into ``parser.error`` lines (exit status 2)."""
    args = parser.parse_args(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():  # signal handlers live in the main thread
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        act(args)
    except KeyboardInterrupt as err:
        print(f"{parser.prog}: {'terminated' if isinstance(err, Terminated) else 'interrupted'}", file=sys.stderr)
        sys.exit(143 if isinstance(err, Terminated) else 130)
    except REFUSALS as err:
        if os.environ.get("HUSLS_TRACEBACK") == "1" or not raised_by_package(err):
            raise
        parser.error(one_line(err))
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
