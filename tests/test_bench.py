"""The benchmark: cells run in worker processes, scores, the table, the JSON, the plot and the doc section."""

from __future__ import annotations

import json
import math
import os
import signal
import threading

import matplotlib.image
import numpy as np
import pytest

from testbed import bench
from testbed.cli import main


@pytest.mark.slow
def test_bench_command_two_worlds_two_agents(capsys, tmp_path):
    out = tmp_path / "bench"
    status = main(
        [
            "bench",
            "--worlds",
            "grid_1D",
            "fruit",
            "--agents",
            "random",
            "expert",
            "--seeds",
            "1",
            "--steps",
            "300",
            "--jobs",
            "2",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    stdout, stderr = capsys.readouterr()
    assert status == 0, stderr

    # the table: a header, a separator and one row per world x agent, in the order asked for
    rows = [line for line in stdout.splitlines() if line.startswith("| ")]
    assert rows[0].startswith(
        "| world | agent | runs | last-half reward | normalized | ms/step | BECCA 0.6.2 (published) |"
    )
    body = [[col.strip() for col in row.strip("|").split("|")] for row in rows[1:]]
    assert [(r[0], r[1]) for r in body] == [
        ("grid_1D", "random"),
        ("grid_1D", "expert"),
        ("fruit", "random"),
        ("fruit", "expert"),
    ]
    for r in body:
        assert r[2] == "1"
        assert r[4] == ("0.00" if r[1] == "random" else "1.00")  # normalized against themselves
        assert float(r[5]) > 0

    data = json.loads((out / "results.json").read_text())
    cells = data["cells"]
    assert len(cells) == 4
    for cell in cells:
        assert cell["steps"] == 300 and cell["seed"] == 0 and cell["error"] is None
        assert (
            -1 <= cell["last_half_mean"] <= 1
            and -1 <= cell["mean"] <= 1
            and cell["ms_per_step"] > 0
        )
        assert (
            len(cell["curve"]) == len(cell["curve_steps"]) == 100 and cell["curve_steps"][-1] == 300
        )
        # the curve is the run's rewards downsampled: its mean is the run's mean
        assert np.mean(cell["curve"]) == pytest.approx(cell["mean"])
    by = {(c["world"], c["agent"]): c for c in cells}
    for world in ("grid_1D", "fruit"):
        assert by[(world, "expert")]["last_half_mean"] > by[(world, "random")]["last_half_mean"]
    # each cell equals the same cell run in this process: workers build the same world and agent
    again = bench.run_cell("fruit", "random", 0, 300)
    assert again.curve == pytest.approx(by[("fruit", "random")]["curve"])
    assert {row["world"] for row in data["summary"]} == {"grid_1D", "fruit"}
    assert (
        data["meta"]["steps"] == 300
        and data["meta"]["seeds"] == [0]
        and not data["meta"]["interrupted"]
    )

    assert (out / "table.md").read_text().strip() == stdout.strip()
    image = matplotlib.image.imread(out / "curves.png")
    assert image.shape[1] > image.shape[0] > 100 and image[..., :3].std() > 0.01


def cell(world, agent, seed, score, ms=1.0, **extra):
    return {
        "world": world,
        "agent": agent,
        "seed": seed,
        "steps": 10,
        "steps_requested": 10,
        "last_half_mean": score,
        "mean": score,
        "ms_per_step": ms,
        "curve": [score] * 5,
        "curve_steps": [2, 4, 6, 8, 10],
        "error": None,
        **extra,
    }


def test_normalized_score_per_seed_else_against_means():
    cells = [
        cell("w", "random", 0, 0.0),
        cell("w", "expert", 0, 1.0),
        cell("w", "becca", 0, 0.5),
        cell("w", "random", 1, 0.2),
        cell("w", "expert", 1, 0.6),
        cell("w", "becca", 1, 0.5),
        # seed 2 has no random or expert run: against their means (0.1 and 0.8)
        cell("w", "becca", 2, 0.45),
        # a world without an expert run: no normalized score
        cell("v", "random", 0, 0.0),
        cell("v", "becca", 0, 0.3),
    ]
    scores = bench.normalized_scores(cells)
    assert scores[:7] == pytest.approx([0.0, 1.0, 0.5, 0.0, 1.0, 0.75, 0.5])
    assert math.isnan(scores[7]) and math.isnan(scores[8])

    rows = {(r["world"], r["agent"]): r for r in bench.summarize(cells)}
    becca_row = rows[("w", "becca")]
    assert becca_row["seeds"] == 3
    assert becca_row["normalized"] == pytest.approx(0.5833333)
    assert becca_row["normalized_std"] == pytest.approx(np.std([0.5, 0.75, 0.5], ddof=1))
    assert becca_row["last_half_mean"] == pytest.approx(np.mean([0.5, 0.5, 0.45]))
    assert math.isnan(rows[("v", "becca")]["normalized"])


def test_table_marks_failures_and_shows_published_scores():
    cells = [
        cell("grid_1D", "becca", 0, 0.3, ms=2.0),
        cell("grid_1D", "becca", 1, 0.5, ms=4.0),
        cell("grid_1D", "random", 0, 0.0),
        cell("grid_1D", "random", 1, 0.1),
        {
            "world": "grid_1D",
            "agent": "expert",
            "seed": 0,
            "steps": 0,
            "steps_requested": 10,
            "error": "NotImplementedError: world 'grid_1D' has no expert",
        },
    ]
    table = bench.table_markdown(cells)
    rows = {
        tuple(c.strip() for c in line.strip("|").split("|")[:2]): line
        for line in table.splitlines()
        if line.startswith("| grid_1D")
    }
    assert "| 2 | +0.400 ± 0.141 | — | 3.000 | 0.890 |" in rows[("grid_1D", "becca")]
    assert rows[("grid_1D", "random")].endswith("|  |")  # published score only beside becca
    assert "0 (1 failed)" in rows[("grid_1D", "expert")]
    assert "grid_1D/expert seed 0: NotImplementedError: world 'grid_1D' has no expert" in table
    assert "train 1e4 steps, then test 1e4 steps" in table
    assert "BECCA 0.6.2" not in bench.table_markdown(cells, published=False)


def test_learning_curve_window_means():
    ends, means = bench.learning_curve(np.arange(10.0), points=4)
    assert ends.tolist() == [2, 5, 7, 10]
    assert means.tolist() == [0.5, 3.0, 5.5, 8.0]
    ends, means = bench.learning_curve([1.0, -1.0], points=100)
    assert ends.tolist() == [1, 2] and means.tolist() == [1.0, -1.0]
    assert bench.learning_curve([], 10)[0].size == 0


def test_split_seed_gives_distinct_reproducible_seeds():
    assert bench.split_seed(None) == (None, None)
    world, agent = bench.split_seed(7)
    assert (
        world != agent
        and bench.split_seed(7) == (world, agent)
        and bench.split_seed(8) != (world, agent)
    )


def test_run_bench_rejects_bad_names_before_running():
    with pytest.raises(ValueError, match="unknown world 'nowhere'"):
        bench.run_bench(["nowhere"], ["random"], [0], 10)
    with pytest.raises(
        ValueError, match=f"unknown agent 'genius'; expected one of {', '.join(bench.AGENTS)}"
    ):
        bench.run_bench(["grid_1D"], ["genius"], [0], 10)


def test_failing_cell_is_recorded_and_the_rest_goes_on(capsys):
    cells, interrupted = bench.run_cells(
        [
            {"world": "grid_1D", "agent": "random", "seed": 0, "steps": 20},
            {
                "world": "grid_1D",
                "agent": "random",
                "seed": 0,
                "steps": 20,
                "options": {"delay": -1},
            },
        ],
        jobs=1,
    )
    assert not interrupted
    assert cells[0].error is None and cells[0].steps == 20
    assert cells[1].error.startswith("ValueError: grid_1D option 'delay'")
    assert "failed: ValueError" in capsys.readouterr().err


def test_write_doc_section_and_figure(tmp_path):
    doc, figure = tmp_path / "benchmarks.md", tmp_path / "figures" / "bench_classic.png"
    doc.write_text("# Benchmarks\n\n<!-- BEGIN other -->\nkeep this\n<!-- END other -->\n")
    cells = [
        cell("grid_1D", "becca", 0, 0.3),
        cell("grid_1D", "random", 0, 0.0),
        cell("grid_1D", "expert", 0, 0.6),
    ]
    meta = {
        "worlds": ["grid_1D"],
        "agents": ["becca", "random", "expert"],
        "seeds": [0],
        "steps": 10,
        "jobs": 2,
        "wall_seconds": 90.0,
        "interrupted": False,
        "command": None,
        "load_average": 3.25,
        "cores": 2,
    }
    bench.write_doc({"meta": meta, "cells": cells}, doc=doc, figure=figure)
    text = doc.read_text()
    assert "keep this" in text
    section = text.split("<!-- BEGIN classic -->")[1].split("<!-- END classic -->")[0]
    assert "| grid_1D | becca | 1 | +0.300 | 0.50 | 1.000 | 0.890 |" in section
    assert (
        "becca bench --worlds grid_1D --agents becca random expert --seeds 1 --steps 10 --doc"
        in section
    )
    assert "![learning curves](figures/bench_classic.png)" in section
    assert "load average was 3.2 on 2 cores" in section
    assert "_Measured " in section
    assert matplotlib.image.imread(figure).shape[0] > 100


@pytest.mark.slow
def test_ctrl_c_in_the_parent_stops_workers_and_keeps_their_steps():
    # Four cells far too long to finish; Ctrl-C reaches only this (the parent) process.
    steps = 2_000_000
    specs = [{"world": "grid_1D", "agent": "random", "seed": s, "steps": steps} for s in range(4)]
    timer = threading.Timer(5.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        cells, interrupted = bench.run_cells(specs, jobs=2)
    finally:
        timer.cancel()
    assert interrupted
    # the two running cells came back cut short with what they did; the two queued never started
    assert [c.seed for c in cells] == [0, 1]
    for c in cells:
        assert c.interrupted and c.error is None
        assert 0 < c.steps < steps and len(c.curve) == 100


@pytest.mark.slow
def test_a_rendering_mujoco_world_runs_in_worker_processes():
    # arm_camera renders its 5x5 view with MuJoCo's offscreen OpenGL at every step
    specs = [
        {"world": "arm_camera", "agent": agent, "seed": 0, "steps": 60}
        for agent in ("random", "expert")
    ]
    cells, interrupted = bench.run_cells(specs, jobs=2)
    assert not interrupted
    assert [c.error for c in cells] == [None, None] and [c.steps for c in cells] == [60, 60]
    assert cells[1].last_half_mean > cells[0].last_half_mean
    here = bench.run_cell("arm_camera", "random", 0, 60)
    assert here.curve == pytest.approx(cells[0].curve)


@pytest.mark.slow
def test_cells_report_as_they_end_and_can_be_recorded(tmp_path):
    from testbed.logs import read

    log = tmp_path / "cell.mcap"
    specs = [
        {
            "world": "fruit",
            "agent": "expert",
            "seed": 1,
            "steps": 50,
            "record": log,
            "record_options": {"metadata": {"sweep": "test"}},
        },
        {"world": "fruit", "agent": "random", "seed": 1, "steps": 50},
    ]
    seen = []
    cells, _ = bench.run_cells(specs, jobs=2, on_result=lambda i, c: seen.append((i, c.agent)))
    assert sorted(seen) == [(0, "expert"), (1, "random")]
    episode = read(log)
    assert episode.metadata["sweep"] == "test" and episode.rewards.shape == (50,)
    # with 50 steps and 100 curve points the curve is the reward of every step
    np.testing.assert_allclose(episode.rewards, cells[0].curve)


def test_the_stamp_names_the_date_the_commit_and_the_machine(monkeypatch):
    from testbed import benchdoc

    monkeypatch.setattr(benchdoc, "revision", lambda: "abc1234-dirty")
    assert " at commit abc1234 with uncommitted changes on " in benchdoc.stamp()
    monkeypatch.setattr(benchdoc, "revision", lambda: "abc1234")
    line = benchdoc.stamp()
    assert line.startswith("Measured 20") and " at commit abc1234 on " in line
    assert benchdoc.machine() in line
    monkeypatch.setattr(benchdoc, "revision", lambda: None)
    assert " at no git commit on " in benchdoc.stamp()


def test_the_revision_is_this_checkouts_head():
    import subprocess

    from testbed import benchdoc

    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=benchdoc.DOC.parents[1]
    ).stdout.strip()
    described = benchdoc.revision().removesuffix("-dirty")
    assert head.startswith(described.rsplit("-g", 1)[-1])  # a tag's name, then -N-g<hash>
