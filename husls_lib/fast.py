"""The one fast-mode switch: ``HUSLS_FAST=1`` (set by the test run) shrinks every notebook.

Fast mode changes sizes (steps, seeds, durations, image sizes), never code paths::

    from husls_lib.fast import pick
    n_seeds = pick(full=10, fast=2)
"""
from __future__ import annotations

import os

ENV_VAR = "HUSLS_FAST"


def fast_mode() -> bool:
    """True when ``HUSLS_FAST`` is set to 1/true/yes (case-insensitive)."""
    value = os.environ.get(ENV_VAR, "").strip().lower()
    if value in ("", "0", "false", "no"):
        return False
    if value in ("1", "true", "yes"):
        return True
    raise ValueError(f"{ENV_VAR}={value!r}; allowed: 1/true/yes or 0/false/no (or unset)")


def pick(full, fast):
    """``fast`` in fast mode, else ``full``."""
    return fast if fast_mode() else full
