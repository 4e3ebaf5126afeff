"""scripts/bench_control.py: CartPole's episodes are counted from the world, not guessed from rewards."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/ is not installed
from scripts import bench_control  # noqa: E402


def test_a_run_counts_the_episodes_and_falls_of_its_second_half():
    cell = bench_control.run_one(("random", 0, 400, None))
    assert cell["steps"] == 400
    # A random agent drops the pole within about 20 steps, long before the 500-step limit,
    # so every episode ending in the second half ends with a fall.
    assert cell["episodes_second_half"] == cell["falls_second_half"] > 5
    assert cell["mean_episode"] == pytest.approx(200 / cell["episodes_second_half"])
    table = bench_control.table([{**cell, "agent": "becca"}], 400, 1)
    assert "| becca |" in table and "**no**" in table
