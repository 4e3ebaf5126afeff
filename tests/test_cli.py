"""The becca command line: every subcommand on a tiny run, its exit status and its output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

import worlds
from becca import World
from testbed import bench
from testbed.cli import main, parse_options, parse_value, source_of

BECCA = Path(sys.executable).with_name("becca")


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def assert_usage_error(status: int, err: str, *fragments: str) -> None:
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("becca: error: "), err
    for fragment in fragments:
        assert fragment in lines[0]


def assert_png(path: Path) -> np.ndarray:
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert image[..., :3].std() > 0.01  # not a blank canvas
    return image


def summary_value(out: str, label: str) -> str:
    for line in out.splitlines():
        if line.strip().startswith(label):
            return line.strip()[len(label) :].strip()
    raise AssertionError(f"no {label!r} line in:\n{out}")


# Option parsing --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, value",
    [
        ("3", 3),
        ("-2", -2),
        ("0.5", 0.5),
        ("1e-3", 1e-3),
        ("true", True),
        ("False", False),
        ("cell", "cell"),
        ('"7"', "7"),
        ("[1, 2]", [1, 2]),
        ("", ""),
    ],
)
def test_parse_value(text, value):
    parsed = parse_value(text)
    assert parsed == value and type(parsed) is type(value)


def test_parse_options():
    assert parse_options(["energy_cost=0", "sensing=axes", "delay=2"]) == {
        "energy_cost": 0,
        "sensing": "axes",
        "delay": 2,
    }


# becca worlds ----------------------------------------------------------------------------------


@pytest.mark.slow
def test_worlds_lists_names_descriptions_and_sources(capsys):
    status, out, _ = run_cli(capsys, "worlds")
    assert status == 0
    lines = {line.split()[0]: line for line in out.splitlines()}
    for entry in worlds.entries():
        name = entry.name + ("<name>" if entry.name.endswith(":") else "")
        assert name in lines
        assert entry.description in lines[name] and source_of(entry) in lines[name]
    assert set(bench.CLASSIC_WORLDS) <= set(lines)
    assert "worlds.classic.grid" in lines["grid_1D"]


# becca run -------------------------------------------------------------------------------------


def test_run_draws_a_bar_where_stderr_is_a_terminal(capsys, monkeypatch):
    from testbed import progress

    monkeypatch.setattr(progress, "is_terminal", lambda stream=None: True)
    status, _, err = run_cli(capsys, "run", "grid_1D", "--steps", "300", "--agent", "random")
    assert status == 0 and "300/300" in err and "mean_reward" in err


@pytest.mark.slow
def test_run_prints_summary_matching_the_benchmark_cell(capsys, tmp_path):
    plot = tmp_path / "reward.png"
    status, out, err = run_cli(
        capsys,
        "run",
        "grid_1D",
        "--steps",
        "300",
        "--seed",
        "4",
        "--agent",
        "random",
        "--plot",
        str(plot),
    )
    assert status == 0
    assert summary_value(out, "steps") == "300"
    # progress went to stderr: as lines, since stderr is not a terminal here
    assert err.startswith("grid_1D: step 300 of 300 (100%), ") and "mean reward" in err
    # the same world, agent kind and seed give the same run as the benchmark's cell
    cell = bench.run_cell("grid_1D", "random", 4, 300)
    assert float(summary_value(out, "mean reward")) == pytest.approx(cell.mean, abs=1e-4)
    assert float(summary_value(out, "last-half mean")) == pytest.approx(
        cell.last_half_mean, abs=1e-4
    )
    assert float(summary_value(out, "ms/step").split()[0]) > 0
    assert_png(plot)


def test_run_passes_world_options(capsys):
    # no energy cost and no rewarded cells reachable by chance cannot both hold, so compare two costs
    status_free, out_free, _ = run_cli(
        capsys,
        "run",
        "grid_1D",
        "--steps",
        "300",
        "--seed",
        "1",
        "--agent",
        "random",
        "--quiet",
        "--option",
        "energy_cost=0",
    )
    status_dear, out_dear, _ = run_cli(
        capsys,
        "run",
        "grid_1D",
        "--steps",
        "300",
        "--seed",
        "1",
        "--agent",
        "random",
        "--quiet",
        "--option",
        "energy_cost=0.2",
    )
    assert status_free == status_dear == 0
    assert (
        float(summary_value(out_dear, "mean reward"))
        < float(summary_value(out_free, "mean reward")) - 0.1
    )


@pytest.mark.parametrize(
    "argv, fragments",
    [
        (["run", "no_such_world"], ["unknown world 'no_such_world'", "grid_1D"]),
        (["run", "grid_1D", "--option", "bogus=1"], ["has no option 'bogus'", "energy_cost"]),
        (
            ["run", "grid_1D", "--option", "jump_fraction=1.5"],
            ["jump_fraction", "1.5", "[0.0, 1.0]"],
        ),
        (["run", "grid_1D", "--option", "noequals"], ["bad --option 'noequals'", "name=value"]),
        (["run", "grid_1D", "--option", "a=1", "--option", "a=2"], ["given twice"]),
        (["run", "grid_1D", "--steps", "0"], ["--steps must be a positive integer"]),
        (["run", "grid_1D", "--steps", "many"], ["--steps", "invalid int value"]),
        (["run", "grid_1D", "--agent", "genius"], ["--agent", "invalid choice"]),
        (
            ["run", "grid_1D", "--agent", "random", "--save", "a.npz"],
            ["BECCA agents only", "--agent becca or becca-paper"],
        ),
        (["run", "grid_1D", "--resume", "/nonexistent/agent.npz"], ["--resume", "no such file"]),
        (["run", "grid_1D", "--plot", "/nonexistent/dir/reward.png"], ["--plot", "does not exist"]),
        (["frobnicate"], ["invalid choice", "frobnicate"]),
        ([], ["required"]),
        (["replay", "/nonexistent/run.mcap", "--video", "out.mp4"], ["no such file"]),
        (["report", "/nonexistent/run.mcap"], ["no such file"]),
        (
            ["bench", "--worlds", "no_such_world", "--steps", "10"],
            ["unknown world 'no_such_world'"],
        ),
        (["bench", "--agents", "genius"], ["invalid choice"]),
        (["bench", "--seeds", "0"], ["--seeds must be a positive integer"]),
    ],
)
def test_bad_input_is_one_line_and_status_2(capsys, argv, fragments):
    status, out, err = run_cli(capsys, *argv)
    assert_usage_error(status, err, *fragments)
    assert out == ""


def test_save_refuses_to_overwrite_without_force(capsys, tmp_path):
    existing = tmp_path / "agent.npz"
    existing.write_bytes(b"keep me")
    status, _, err = run_cli(capsys, "run", "grid_1D", "--steps", "5", "--save", str(existing))
    assert_usage_error(status, err, "already exists", "--force")
    assert existing.read_bytes() == b"keep me"


class Interrupting(World):
    """A world in which Ctrl-C is pressed during step ``at``."""

    name = "interrupting"
    n_observations = 2
    n_actions = 2

    def __init__(self, at: int = 150) -> None:
        super().__init__(at=at)
        self.at, self.t = at, 0

    def reset(self, seed=None):
        self.t = 0
        return np.array([1.0, 0.0])

    def step(self, action):
        self.t += 1
        if self.t == self.at:
            raise KeyboardInterrupt
        return np.array([0.0, 1.0]) if self.t % 2 else np.array([1.0, 0.0]), 0.5 * (self.t % 2)


def test_ctrl_c_keeps_what_was_done(capsys, tmp_path, monkeypatch):
    worlds.registry._load()
    monkeypatch.setitem(
        worlds.registry._REGISTRY,
        "interrupting",
        worlds.registry.Entry("interrupting", Interrupting, "test world", "tests"),
    )
    plot = tmp_path / "reward.png"
    status, out, _ = run_cli(
        capsys,
        "run",
        "interrupting",
        "--steps",
        "1000",
        "--agent",
        "random",
        "--quiet",
        "--plot",
        str(plot),
        "--option",
        "at=151",
    )
    assert status == 130
    assert summary_value(out, "steps") == "150 of 1000 (interrupted)"
    assert float(summary_value(out, "mean reward")) == pytest.approx(0.25)
    assert_png(plot)


@pytest.mark.slow
def test_console_script_errors_without_traceback():
    done = subprocess.run(
        [str(BECCA), "run", "no_such_world", "--steps", "3"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.strip().startswith("becca: error: unknown world 'no_such_world'")
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
    helped = subprocess.run([str(BECCA), "--help"], capture_output=True, text=True, timeout=120)
    assert helped.returncode == 0
    for command in ("worlds", "run", "bench", "replay", "report"):
        assert command in helped.stdout


# --save / --resume / --record ------------------------------------------------------------------


def test_save_then_resume_continues_the_same_agent(capsys, tmp_path):
    import becca

    saved = tmp_path / "agent.npz"
    status, out, _ = run_cli(
        capsys, "run", "grid_1D", "--steps", "150", "--seed", "0", "--quiet", "--save", str(saved)
    )
    assert status == 0 and summary_value(out, "saved agent") == str(saved)
    # becca reports what it has built
    assert summary_value(out, "agent").endswith("model pairs")
    first = becca.Agent.load(saved)
    assert (first.n_observations, first.n_actions, first.steps) == (9, 8, 150)

    # resuming into the same file is allowed without --force; the agent goes on counting
    status, out, _ = run_cli(
        capsys,
        "run",
        "grid_1D",
        "--steps",
        "50",
        "--seed",
        "1",
        "--quiet",
        "--resume",
        str(saved),
        "--save",
        str(saved),
    )
    assert status == 0
    assert becca.Agent.load(saved).steps == 200

    # an agent saved for one world does not fit another
    status, _, err = run_cli(capsys, "run", "fruit", "--steps", "10", "--resume", str(saved))
    assert_usage_error(status, err, "--resume", "9 observations and 8 actions", "world 'fruit'")

    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(saved.read_bytes()[:100])
    status, _, err = run_cli(capsys, "run", "grid_1D", "--steps", "10", "--resume", str(corrupt))
    assert_usage_error(status, err, "corrupt.npz")


def test_record_writes_a_log_and_never_overwrites_without_force(capsys, tmp_path):
    from testbed.logs import read

    log = tmp_path / "run.mcap"
    status, out, _ = run_cli(
        capsys,
        "run",
        "grid_1D",
        "--steps",
        "120",
        "--seed",
        "2",
        "--agent",
        "expert",
        "--quiet",
        "--record",
        str(log),
    )
    assert status == 0 and summary_value(out, "recording") == str(log)
    episode = read(log)
    assert episode.rewards.shape == (120,) and episode.actions.shape == (120, 8)
    assert float(summary_value(out, "mean reward")) == pytest.approx(
        episode.rewards.mean(), abs=1e-4
    )
    assert episode.metadata["world"] == "grid_1D" and episode.metadata["agent"] == "expert"
    assert episode.end["steps"] == 120

    before = log.read_bytes()
    status, _, err = run_cli(
        capsys, "run", "grid_1D", "--steps", "10", "--quiet", "--record", str(log)
    )
    assert_usage_error(status, err, "already exists")
    assert log.read_bytes() == before
    status, _, _ = run_cli(
        capsys, "run", "grid_1D", "--steps", "10", "--quiet", "--record", str(log), "--force"
    )
    assert status == 0 and read(log).rewards.shape == (10,)


@pytest.mark.slow
def test_replay_and_report_a_recorded_run(capsys, tmp_path):
    import cv2

    log, video, report = tmp_path / "run.mcap", tmp_path / "run.mp4", tmp_path / "run.png"
    status, _, _ = run_cli(
        capsys,
        "run",
        "image_1D",
        "--steps",
        "60",
        "--seed",
        "0",
        "--agent",
        "random",
        "--quiet",
        "--record",
        str(log),
    )
    assert status == 0

    status, out, _ = run_cli(capsys, "replay", str(log), "--video", str(video))
    assert status == 0 and out.strip() == f"video: {video} (60 frames)"
    capture = cv2.VideoCapture(str(video))
    frames = 0
    while capture.read()[0]:
        frames += 1
    capture.release()
    assert frames == 60

    status, out, _ = run_cli(capsys, "report", str(log))  # the default name: the log's, with .png
    assert status == 0 and out.strip() == f"report: {report}"
    assert_png(report)

    garbage = tmp_path / "garbage.mcap"
    garbage.write_text("not a log")
    for argv in (["replay", str(garbage), "--video", str(video)], ["report", str(garbage)]):
        status, _, err = run_cli(capsys, *argv)
        assert_usage_error(status, err, "garbage.mcap", "not an MCAP file")
