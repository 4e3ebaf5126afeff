"""Sweeps: file validation, cells and keys, the local pool and Ray giving one table, resume, failures."""

from __future__ import annotations

import math
import os
import signal
from pathlib import Path

import matplotlib.image
import pytest

from testbed import bench, logs, sweep
from testbed.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "sweeps"

# Two tiny worlds, BECCA at two exploration rates, two seeds; the sweep adds a random and an
# expert run per world and seed: 2 x (2 x 2 + 2 + 2) = 16 cells of 300 steps, each BECCA run recorded.
SMALL = """
name = "small"
steps = 300
seeds = 2
agents = ["becca"]
record = true
worlds = ["grid_1D", "fruit"]

[config]
exploration = [0.1, 0.3]
"""


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def reproducible(rows):
    """The rows without what differs between two runs of the same cells: timings, revision, log directory."""
    drop = (*sweep.TIMING_COLUMNS, "revision")
    return [
        {k: (Path(v).name if k == "log" and v else v) for k, v in row.items() if k not in drop}
        for row in rows
    ]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small sweep run once through the command line on the local pool (2 processes)."""
    tmp = tmp_path_factory.mktemp("small")
    file = write(tmp, SMALL)
    out = tmp / "out"
    status = main(["sweep", str(file), "--out", str(out), "--jobs", "2", "--quiet"])
    return file, out, status


# The file and its cells ----------------------------------------------------------------------


def test_file_expands_into_cells_with_reference_runs():
    spec = sweep.parse(
        {
            "steps": [200, 400],
            "seeds": {"start": 3, "stop": 5},
            "agents": ["becca", "random"],
            "worlds": [
                {
                    "name": "grid_1D",
                    "options": {
                        "jump_fraction": {"start": 0.0, "stop": 0.2, "num": 3},
                        "energy_cost": 0.02,
                    },
                }
            ],
            "config": {"exploration": [0.1, 0.2], "learner": "paper"},
        }
    )
    cells = spec.cells
    # 3 jump fractions x 2 step counts x (2 configs of becca + random + expert reference) x 2 seeds
    assert len(cells) == 3 * 2 * 4 * 2 == len({c.key for c in cells})
    assert {c.seed for c in cells} == {3, 4} and {c.steps for c in cells} == {200, 400}
    assert {c.options["jump_fraction"] for c in cells} == {0.0, 0.1, 0.2} and {
        c.options["energy_cost"] for c in cells
    } == {0.02}
    becca = [c for c in cells if c.agent == "becca"]
    assert {c.config["exploration"] for c in becca} == {0.1, 0.2} and all(
        c.config["learner"] == "paper" for c in becca
    )
    assert all(c.config is None for c in cells if c.agent != "becca")
    # random was asked for, so it is not a reference; expert was not, so it is one
    assert {(c.agent, c.reference) for c in cells} == {
        ("becca", False),
        ("random", False),
        ("expert", True),
    }


def test_cell_key_is_a_stable_hash_of_the_settings():
    cell = sweep.Cell("grid_1D", "becca", 0, 500, {}, {"exploration": 0.1})
    # a change here would make every existing sweep table rerun from scratch
    assert cell.key == "e17d031640d10b34"
    assert (
        sweep.Cell("grid_1D", "becca", 0, 500, {}, {"exploration": 0.1}, reference=True).key
        == cell.key
    )
    others = [
        sweep.Cell("grid_1D", "becca", 1, 500, {}, {"exploration": 0.1}),
        sweep.Cell("grid_1D", "becca", 0, 501, {}, {"exploration": 0.1}),
        sweep.Cell("grid_1D", "becca", 0, 500, {"delay": 1}, {"exploration": 0.1}),
        sweep.Cell("grid_1D", "becca", 0, 500, {}, {"exploration": 0.2}),
        sweep.Cell("fruit", "becca", 0, 500, {}, {"exploration": 0.1}),
    ]
    assert len({cell.key, *(c.key for c in others)}) == 6


@pytest.mark.parametrize(
    "value, expected",
    [
        ({"start": 0.1, "stop": 0.4, "step": 0.1}, [0.1, 0.2, 0.3]),
        ({"start": 0.0, "stop": 1.0, "num": 3}, [0.0, 0.5, 1.0]),
        ({"start": 1e-3, "stop": 1e-1, "num": 3, "log": True}, [1e-3, 1e-2, 1e-1]),
        ({"start": 0.3, "stop": 0.9, "num": 2}, [0.3, 0.9]),
        ([0.5, 0.7], [0.5, 0.7]),
        (0.25, [0.25]),
    ],
)
def test_config_values_lists_and_ranges(value, expected):
    spec = sweep.parse(
        {"steps": 10, "worlds": ["fruit"], "config": {"nucleation_threshold": value}},
        check_worlds=False,
    )
    values = [c.config["nucleation_threshold"] for c in spec.cells if c.agent == "becca"]
    assert values == pytest.approx(expected) and all(type(v) is float for v in values)


def test_integer_ranges_stay_integers_and_list_options_are_wrapped():
    spec = sweep.parse(
        {
            "steps": {"start": 100, "stop": 300, "num": 3},
            "seeds": [7],
            "worlds": [
                {
                    "name": "grid_1D",
                    "options": {"n_distractors": {"start": 0, "stop": 6, "step": 3}},
                }
            ],
        },
    )
    assert sorted({c.steps for c in spec.cells}) == [100, 200, 300]
    assert sorted({c.options["n_distractors"] for c in spec.cells}) == [0, 3]
    assert {c.seed for c in spec.cells} == {7}
    literal = sweep.parse(
        {"steps": 10, "worlds": [{"name": "x", "options": {"sizes": [[1, 2]]}}]}, check_worlds=False
    )
    assert {str(c.options["sizes"]) for c in literal.cells} == {"[1, 2]"}


BAD = [
    ("colour = 1", "colour", "unknown key"),
    ("[config]\nexplore = [0.1]", "config.explore", "unknown Config field"),
    (
        "[config]\nexploration = [0.1, 2.0]",
        "config.exploration",
        "Config.exploration must be a number in [0.0, 1.0], got 2.0",
    ),
    (
        "[config]\nexploration = {start = 0.5, stop = 0.1, step = 0.1}",
        "config.exploration",
        "is empty",
    ),
    (
        "[config]\nexploration = {start = 0.1, stop = 0.3}",
        "config.exploration",
        "needs one of 'step' and 'num'",
    ),
    (
        "[config]\nexploration = {start = 0.1, stop = 0.3, num = 3, by = 1}",
        "config.exploration.by",
        "unknown range key",
    ),
    (
        "[config]\nexploration = {start = 0.1, stop = 0.3, num = 1}",
        "config.exploration.num",
        "integer >= 2",
    ),
    ("[config]\nexploration = [0.1, 0.1]", "config.exploration", "appears twice"),
    ("[config]\nexploration = []", "config.exploration", "empty list"),
    ("agents = ['random']\n[config]\nexploration = 0.1", "config", "has no 'becca'"),
    ("agents = ['becca', 'sarsa']", "agents[1]", "unknown agent kind 'sarsa'"),
    ("seeds = 0", "seeds", ">= 1"),
    ("seeds = [0, -1]", "seeds", "integers >= 0"),
    ("record = 'yes'", "record", "true or false"),
]


@pytest.mark.parametrize("extra, key, message", BAD, ids=[b[1] + ":" + b[2][:20] for b in BAD])
def test_bad_file_exits_2_naming_the_file_and_key(tmp_path, capsys, extra, key, message):
    head, _, tail = extra.partition("[config]")
    text = f"steps = 10\nworlds = ['grid_1D']\n{head}\n" + (f"[config]{tail}\n" if tail else "")
    file = write(tmp_path, text, "bad.toml")
    assert main(["sweep", str(file), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"sweep file {file}: key '{key}': " in err and message in err, err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


@pytest.mark.parametrize(
    "text, key, message",
    [
        ("steps = 10\nworlds = ['grid_9D']", "worlds[0].name", "unknown world 'grid_9D'"),
        (
            "steps = 10\n[[worlds]]\nname = 'grid_1D'\noptions = {jump_fraction = [0.1, 1.2]}",
            "worlds[0].options.jump_fraction",
            "outside the expected range [0.0, 1.0]",
        ),
        (
            "steps = 10\n[[worlds]]\nname = 'grid_1D'\noptions = {jump = 0.1}",
            "worlds[0].options.jump",
            "has no option 'jump'",
        ),
        ("steps = 10\nworlds = [{name = 'fruit', seed = 3}]", "worlds[0].seed", "unknown key"),
        ("worlds = ['fruit']", "steps", "missing"),
        ("steps = [1, 10]\nworlds = ['fruit']", "steps", "integers >= 2"),
    ],
)
def test_bad_worlds_and_steps_exit_2(tmp_path, capsys, text, key, message):
    file = write(tmp_path, text, "bad.toml")
    assert main(["sweep", str(file), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"sweep file {file}: key '{key}': " in err and message in err, err


def test_unreadable_files_exit_2(tmp_path, capsys):
    file = write(tmp_path, "steps = 10\nworlds = ['fruit'", "broken.toml")
    assert main(["sweep", str(file)]) == 2
    assert f"sweep file {file}: not valid TOML" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["sweep", str(file), "--address", "auto"]) == 2
    assert "--address goes with --backend ray" in capsys.readouterr().err


def test_example_sweeps_load():
    files = sorted(EXAMPLES.glob("*.toml"))
    assert {f.name for f in files} >= {"small.toml", "exploration.toml"}
    for file in files:
        assert len(sweep.load(file)) > 0
    docs = sweep.load(EXAMPLES / "exploration.toml")
    assert len(docs) == 100  # the 100-cell sweep of docs/benchmarks.md
    assert {c.config["exploration"] for c in docs.cells if c.config} == {
        0.0,
        0.05,
        0.1,
        0.15,
        0.2,
        0.25,
        0.3,
        0.35,
    }


# Running it ----------------------------------------------------------------------------------


@pytest.mark.slow
def test_local_sweep_table_scores_logs_and_plot(small):
    file, out, status = small
    assert status == 0
    rows = sweep.read_table(out / "results.csv")
    cells = sweep.load(file).cells
    assert [r["key"] for r in rows] == [c.key for c in cells]  # one row per cell, in sweep order
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == ["key", "world", "agent", "seed", "steps", "reference", "cfg.exploration"]
    for row in rows:
        assert row["error"] is None and row["steps"] == 300
        assert (
            -1 <= row["final"] <= 1 and -1 <= row["last_half_mean"] <= 1 and row["ms_per_step"] > 0
        )
    by = {
        (r["world"], r["agent"], r["seed"], (r["config"] or {}).get("exploration")): r for r in rows
    }
    for world in ("grid_1D", "fruit"):
        for seed in (0, 1):
            low, high = by[(world, "random", seed, None)], by[(world, "expert", seed, None)]
            assert (
                low["reference"] and high["reference"] and low["log"] is None
            )  # references are not recorded
            assert (low["normalized"], high["normalized"]) == (0.0, 1.0)
            run = by[(world, "becca", seed, 0.3)]
            assert run["normalized"] == pytest.approx(
                (run["last_half_mean"] - low["last_half_mean"])
                / (high["last_half_mean"] - low["last_half_mean"])
            )
            assert run["stats"]["pairs"] > 0

    # a row is what the cell gives when run here, and its log holds the run
    run = by[("fruit", "becca", 1, 0.1)]
    again = bench.run_cell("fruit", "becca", 1, 300, config={"exploration": 0.1})
    assert run["last_half_mean"] == again.last_half_mean and run["mean"] == again.mean
    episode = logs.read(run["log"])
    assert Path(run["log"]).parent == out / "logs" and episode.complete and len(episode) == 300
    assert episode.rewards[150:].mean() == pytest.approx(run["last_half_mean"])
    assert episode.rewards[270:].mean() == pytest.approx(run["final"])
    assert episode.metadata["sweep_key"] == run["key"]

    image = matplotlib.image.imread(out / "summary.png")
    assert image.shape[1] > 200 and image[..., :3].std() > 0.01
    meta = (out / "sweep.json").read_text()
    assert '"cells": 16' in meta and '"ran": 16' in meta


@pytest.mark.slow
def test_rerun_skips_finished_cells(small, capsys):
    file, out, _ = small
    before = (out / "results.csv").read_text()
    assert main(["sweep", str(file), "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "16 cells: 0 run, 16 already done, 0 failed" in captured.err
    assert (out / "results.csv").read_text() == before
    assert captured.out.count("| becca |") == 4  # the summary: 2 worlds x 2 exploration rates


@pytest.mark.slow
def test_ray_backend_gives_the_same_table(small, tmp_path):
    pytest.importorskip(
        "ray",
        reason="Ray is not installed; it is in the dev extra: .venv/bin/pip install -e '.[dev]'",
    )
    file, out, _ = small
    assert (
        main(
            [
                "sweep",
                str(file),
                "--out",
                str(tmp_path),
                "--backend",
                "ray",
                "--jobs",
                "2",
                "--quiet",
            ]
        )
        == 0
    )
    local, ray = sweep.read_table(out / "results.csv"), sweep.read_table(tmp_path / "results.csv")
    assert reproducible(ray) == reproducible(local)
    assert all(Path(r["log"]).is_file() for r in ray if not r["reference"])


@pytest.mark.slow
def test_interrupted_sweep_keeps_its_rows_and_resumes(small, tmp_path, monkeypatch):
    file, full, _ = small
    spec = sweep.load(file)
    append = sweep._Table.append
    written = []

    def append_then_ctrl_c(table, row):  # a real SIGINT to this process once 3 cells are in
        append(table, row)
        written.append(row["key"])
        if len(written) == 3:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(sweep._Table, "append", append_then_ctrl_c)
    first = sweep.run(spec, tmp_path, jobs=2)
    monkeypatch.undo()
    assert first.interrupted and 3 <= first.ran < len(spec)
    kept = sweep.read_table(tmp_path / "results.csv")
    assert {r["key"] for r in kept} == set(written) and all(r["error"] is None for r in kept)

    # a process killed mid-write leaves part of a line: it is dropped, and that cell runs again
    with open(tmp_path / "results.csv", "a") as f:
        f.write("0123456789abcdef,grid_1D,becca,0,30")
    second = sweep.run(spec, tmp_path, jobs=2)
    assert (
        not second.interrupted
        and second.skipped == first.ran
        and second.ran == len(spec) - first.ran
    )
    assert reproducible(sweep.read_table(tmp_path / "results.csv")) == reproducible(
        sweep.read_table(full / "results.csv")
    )


@pytest.mark.slow
def test_failing_cell_is_recorded_and_the_sweep_goes_on(tmp_path, capsys):
    # CartPole has no expert: that cell fails, the three others run
    file = write(
        tmp_path,
        "steps = 200\nagents = ['random', 'expert']\nworlds = ['fruit', 'gym:CartPole-v1']\n",
    )
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--out", str(out), "--jobs", "1", "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "4 cells: 4 run, 0 already done, 1 failed" in captured.err
    assert "Failed runs:" in captured.out and "gym:CartPole-v1/expert seed 0" in captured.out
    rows = {(r["world"], r["agent"]): r for r in sweep.read_table(out / "results.csv")}
    failed = rows[("gym:CartPole-v1", "expert")]
    assert failed["error"].startswith(
        "ValueError: world 'gym:CartPole-v1' has no expert"
    ) and math.isnan(failed["last_half_mean"])
    assert all(
        r["error"] is None and r["steps"] == 200
        for k, r in rows.items()
        if k != ("gym:CartPole-v1", "expert")
    )
    assert math.isnan(
        rows[("gym:CartPole-v1", "random")]["normalized"]
    )  # no expert to normalize against
    assert rows[("fruit", "expert")]["normalized"] == 1.0

    # a rerun tries the failed cell again, and only it; the table keeps one row per cell
    assert main(["sweep", str(file), "--out", str(out), "--jobs", "1", "--quiet"]) == 1
    assert "4 cells: 1 run, 3 already done, 1 failed" in capsys.readouterr().err
    assert len(sweep.read_table(out / "results.csv")) == 4


@pytest.mark.slow
def test_damaged_table_is_an_error_naming_the_line(tmp_path, small):
    _, out, _ = small
    lines = (out / "results.csv").read_text().splitlines(keepends=True)
    lines[2] = "not,a,row\n"
    (tmp_path / "results.csv").write_text("".join(lines))
    with pytest.raises(ValueError, match=r"results.csv line 3: bad row"):
        sweep.read_table(tmp_path / "results.csv")
