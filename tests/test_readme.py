"""The README's Python examples run as printed, and what they solve is verified.

A README example that raises, or whose search ends unverified (a setting that stops
converging, a renamed argument), would mislead every new user: each ```python block runs
here in a fresh namespace; a block that leaves a ``best`` result must have it verified.
"""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_readme_example_runs_and_is_verified(i, capsys):
    ns: dict = {"__name__": "readme_example"}
    exec(compile(BLOCKS[i], f"README.md python block {i + 1}", "exec"), ns)
    if "best" in ns:
        assert ns["best"].success, ns["best"].message
