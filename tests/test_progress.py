"""What a long run tells its user on stderr: progress lines where stderr is not a terminal (no
carriage-return bars in a log file), nothing with --quiet, and a reward that never changes.

The commands run in child processes whose stderr is a pipe, as in a batch job's log;
dmc:finger-spin pays only while the finger spins fast, which random actions never make it do.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import becca
import worlds
from testbed import progress
from testbed.sweep.table import read_table

FLAT = "the reward was 0 on each of the first 2,000 steps"


def becca_cli(*argv: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "testbed.cli", *argv],
        capture_output=True, text=True, timeout=300, cwd=cwd, check=False,
    )  # fmt: skip


@pytest.mark.slow
def test_run_warns_of_a_flat_reward_and_prints_lines_not_a_bar(tmp_path):
    done = becca_cli("run", "dmc:finger-spin", "--steps", "2100", "--agent", "random", "--seed", "0",
                     "--json", cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "\r" not in done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 2  # the warning, as the run reaches step 2,000, and the last progress line
    assert lines[0].startswith(f"becca: warning: dmc:finger-spin: {FLAT}, so there is nothing")
    assert lines[-1].startswith("dmc:finger-spin: step 2,100 of 2,100 (100%), ")
    assert json.loads(done.stdout)["flat_reward"] == 0.0
    quiet = becca_cli("run", "dmc:finger-spin", "--steps", "2100", "--agent", "random", "--quiet",
                      "--seed", "0", cwd=tmp_path)  # fmt: skip
    assert quiet.returncode == 0 and quiet.stderr.count("\n") == 1 and FLAT in quiet.stderr
    varied = becca_cli("run", "gym:CartPole-v1", "--steps", "2100", "--agent", "random", "--json",
                       "--quiet", cwd=tmp_path)  # fmt: skip
    assert varied.stderr == "" and json.loads(varied.stdout)["flat_reward"] is None


@pytest.mark.slow
def test_bench_and_sweep_summaries_name_the_flat_cells(tmp_path):
    bench = becca_cli("bench", "--worlds", "dmc:finger-spin", "gym:CartPole-v1", "--agents", "random",
                      "--seeds", "2", "--steps", "2000", "--jobs", "1", "--out", "b", cwd=tmp_path)  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    warnings = [line for line in bench.stderr.splitlines() if "warning" in line]
    assert warnings == [
        f"becca: warning: dmc:finger-spin (random, seeds 0, 1): {FLAT}, so there is nothing to "
        "learn from it yet (a goal these actions never reach, or a reward mapping that loses the "
        "signal: see docs/ecosystem.md)"
    ]
    assert "\r" not in bench.stderr and "bench: 4 of 4 cells (100%)" in bench.stderr
    (tmp_path / "flat.toml").write_text(
        'name = "flat"\nsteps = 2000\nseeds = 1\nagents = ["random"]\n'
        'worlds = ["dmc:finger-spin"]\nreference = false\n'
    )
    sweep = becca_cli("sweep", "flat.toml", "--jobs", "1", "--out", "s", cwd=tmp_path)
    assert sweep.returncode == 0, sweep.stderr
    assert f"becca: warning: dmc:finger-spin (random, seed 0): {FLAT}" in sweep.stderr
    assert "\r" not in sweep.stderr and "sweep flat: 1 of 1 cells (100%)" in sweep.stderr
    (row,) = read_table(tmp_path / "s" / "results.csv")
    assert row["flat_reward"] == 0.0


def test_step_lines_come_every_so_many_seconds():
    seconds = iter(np.arange(0.0, 1e6, 1.0))  # each reading of the clock, one second later
    lines = []

    class Stream:
        def write(self, text):
            lines.extend(t for t in text.splitlines() if t)

        def flush(self):
            pass

    callback = progress.StepLines(every=5.0, stream=Stream(), clock=lambda: next(seconds))
    with worlds.make("grid_1D") as world:
        agent = becca.baselines.make_agent("random", world, seed=0)
        becca.run(agent, world, 1000, seed=0, callbacks=[callback])
    # The clock is read at the start and every 100 steps: a line every 5 readings, and the last.
    assert len(lines) == 3 and lines[-1].startswith("grid_1D: step 1,000 of 1,000 (100%)")
    assert lines[0].startswith("grid_1D: step 500 of 1,000 (50%)")


def test_flat_reward_needs_the_whole_window_and_takes_tiny_changes_as_none():
    assert progress.flat_reward(np.zeros(1999)) is None
    assert progress.flat_reward(np.full(2000, -1.0)) == -1.0
    assert progress.flat_reward(np.r_[np.zeros(1999), 0.5]) is None
    assert progress.flat_reward(np.geomspace(1e-300, 1e-230, 2000)) == 1e-300  # point_mass-easy
