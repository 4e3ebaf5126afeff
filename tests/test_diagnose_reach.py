"""scripts/diagnose_reach.py: its counts tell reaching from holding still."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/ is not installed
from scripts import diagnose_reach  # noqa: E402


def test_the_expert_moves_toward_the_target_and_holds_still_on_it():
    row = diagnose_reach.diagnose("expert", 0, 600, 500)
    assert row["closer"] > 0.9
    assert row["idle in"] > 0.9 and row["idle out"] < 0.1
    assert row["inside"] > 0.3
    assert "| expert | 0 |" in diagnose_reach.table([row])


def test_a_random_agent_chooses_its_direction_at_chance():
    row = diagnose_reach.diagnose("random", 0, 1500, 1500)
    assert 0.3 < row["closer"] < 0.7
    assert row["inside"] < 0.2


def test_a_window_longer_than_the_run_is_refused():
    with pytest.raises(ValueError, match="window is 700, expected 2 to steps"):
        diagnose_reach.diagnose("random", 0, 600, 700)
