"""The command line as scripts use it: drawn seeds recorded, --json, --version, a closed pipe."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from testbed import logs
from testbed.cli import main
from testbed.report import report_title

BECCA = Path(sys.executable).with_name("becca")


def test_a_run_without_seed_records_and_prints_the_seed_it_drew(capsys, tmp_path):
    first = tmp_path / "first.mcap"
    assert main(["run", "grid_1D", "--steps", "150", "--quiet", "--record", str(first)]) == 0
    out = capsys.readouterr().out
    seed = logs.read_metadata(first)["run_seed"]
    assert isinstance(seed, int) and f"seed {seed} (drawn; --seed {seed} repeats this run)" in out
    again = tmp_path / "again.mcap"
    assert (
        main(
            [
                "run",
                "grid_1D",
                "--steps",
                "150",
                "--quiet",
                "--seed",
                str(seed),
                "--record",
                str(again),
            ]
        )
        == 0
    )
    assert "drawn" not in capsys.readouterr().out
    # The drawn seed reproduces the run exactly, and the report's title names it.
    a, b = logs.read(first), logs.read(again)
    np.testing.assert_array_equal(a.actions, b.actions)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    assert a.world_seed is not None and a.world_seed == b.world_seed and a.run_seed == seed
    assert report_title(b).startswith(f"grid_1D  (seed {seed}, 150 steps")


def test_report_title_shows_the_seed_given_not_the_derived_one(capsys, tmp_path):
    log = tmp_path / "run.mcap"
    assert (
        main(["run", "grid_1D", "--steps", "20", "--quiet", "--seed", "7", "--record", str(log)])
        == 0
    )
    episode = logs.read(log)
    assert (
        episode.world_seed != 7 and episode.run_seed == 7
    )  # the world's is derived from the run's
    assert report_title(episode) == "grid_1D  (seed 7, 20 steps)"


def test_run_json_is_one_object(capsys, tmp_path):
    save = tmp_path / "agent.npz"
    assert (
        main(
            [
                "run",
                "grid_1D",
                "--steps",
                "100",
                "--quiet",
                "--seed",
                "3",
                "--json",
                "--save",
                str(save),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert len(out.strip().splitlines()) == 1
    summary = json.loads(out)
    assert summary["world"] == "grid_1D" and summary["seed"] == 3 and summary["steps"] == 100
    assert summary["seed_drawn"] is False and summary["saved_agent"] == str(save) and save.is_file()
    assert -1.0 <= summary["mean_reward"] <= 1.0 and set(summary["agent_stats"]) >= {"pairs"}


def test_check_world_json_is_one_object(capsys):
    assert main(["check-world", "grid_1D", "--steps", "60", "--bar", "1000", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["world"] == "grid_1D" and report["ok"] is True and report["problems"] == []
    assert report["measured"]["bar_ms"] == 1000.0 and "expert_mean" in report["measured"]


def test_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == "becca 0.1.0"


@pytest.mark.slow
def test_a_closed_pipe_ends_output_quietly_and_loses_nothing(tmp_path):
    # `becca run ... | head -1`: the reader is gone before the summary is printed.
    save = tmp_path / "agent.npz"
    process = subprocess.Popen(
        [
            str(BECCA),
            "run",
            "grid_1D",
            "--steps",
            "300",
            "--quiet",
            "--seed",
            "1",
            "--save",
            str(save),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    process.stdout.close()
    stderr = process.stderr.read().decode()
    assert process.wait(timeout=120) == 0
    assert stderr == ""  # no "Broken pipe", no traceback
    assert save.is_file()
    shell = subprocess.run(
        f"'{BECCA}' run grid_1D --steps 50 --quiet | head -1",
        shell=True,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert shell.stdout.startswith("grid_1D: agent becca, seed ") and shell.stderr == ""
