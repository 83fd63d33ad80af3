"""The README's facts about the package itself: the test count, checked against a full run."""
import os
import re
from pathlib import Path

import pytest

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def test_the_readme_states_the_test_count():
    """A full `pytest` (conftest.py records how many tests it collected) runs the number the README says."""
    n = os.environ.get("HUSLS_COLLECTED_TESTS")
    if n is None:
        pytest.skip("a narrowed run: the count is checked by the full `pytest`")
    stated = [int(x) for x in re.findall(r"\((\d+) tests, the", README)]
    assert stated == [int(n)], f"README says {stated}, a full run collects {n}: update README.md"
