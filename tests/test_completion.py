"""Shell completion of ``becca``: bash with argcomplete's registration line, as the README gives it."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from helpers import bash_complete

BIN = Path(sys.executable).parent


@pytest.mark.slow
@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("becca ru", ["run"]),
        ("becca run mu", ["mural", "mural_2d"]),
        ("becca run mural --st", ["--steps"]),
        ("becca check-world gy", ["gym:"]),
        ("becca export log.mcap --mi", ["--minari"]),
    ],
)
def test_bash_completes_commands_worlds_and_options(tmp_path, line, expected):
    assert bash_complete(line, tmp_path, BIN) == expected
