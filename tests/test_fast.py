"""husls_lib.fast: the HUSLS_FAST switch."""
import pytest

from husls_lib import fast


@pytest.mark.parametrize("value,expected", [("1", True), ("true", True), ("YES", True),
                                            ("0", False), ("", False), ("no", False)])
def test_fast_mode_values(monkeypatch, value, expected):
    monkeypatch.setenv(fast.ENV_VAR, value)
    assert fast.fast_mode() is expected
    assert fast.pick(full=10, fast=2) == (2 if expected else 10)


def test_fast_mode_bad_value(monkeypatch):
    monkeypatch.setenv(fast.ENV_VAR, "maybe")
    with pytest.raises(ValueError, match="HUSLS_FAST='maybe'"):
        fast.fast_mode()


def test_test_run_sets_fast_mode():
    assert fast.fast_mode()  # tests/conftest.py sets it for the nbmake kernels too
