"""`becca bsuite`: runs to bsuite's length with its CSV logs, resumes, and is scored by bsuite's
own analysis (under pandas 2) into a table and bsuite's plots; DQN and PPO through the shim."""

from __future__ import annotations

import csv

import numpy as np
import pandas as pd
import pytest

import worlds
from testbed import bsuite_score, bsuite_sweep
from testbed.cli import main


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """random and qlearning on bandit/0 and memory_len/0 (10,000 episodes each), seeds 0 and 1."""
    out = tmp_path_factory.mktemp("bsuite")
    result = bsuite_sweep.run(
        ["bandit/0", "memory_len/0"], ["random", "qlearning"], [0, 1], out, jobs=1
    )
    return out, result


@pytest.mark.slow
def test_each_run_goes_to_bsuites_length_and_its_csv_is_complete(swept):
    out, result = swept
    assert (result["ran"], result["skipped"], result["failed"]) == (8, 0, 0)
    runs = {(r["bsuite_id"], r["agent"], r["seed"]): r for r in bsuite_sweep.read_runs(out)}
    assert len(runs) == 8
    for (bsuite_id, agent, seed), row in runs.items():
        assert row["complete"] == "True" and int(row["episodes"]) == 10_000
        # bandit's episodes are 1 step, memory_len/0's 2: the run stopped at the last one.
        assert int(row["steps"]) == {"bandit/0": 10_000, "memory_len/0": 20_000}[bsuite_id]
        assert bsuite_sweep.is_complete(out, agent, int(seed), bsuite_id)
        assert float(row["wall_seconds"]) > 0 and float(row["ms_per_step"]) > 0


@pytest.mark.slow
def test_a_rerun_skips_complete_runs_and_reruns_a_cut_one(swept):
    out, _ = swept
    again = bsuite_sweep.run(["bandit/0", "memory_len/0"], ["random", "qlearning"], [0, 1], out)
    assert (again["ran"], again["skipped"]) == (0, 8)
    path = bsuite_sweep.csv_path(out, "random", 1, "memory_len/0")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(path, "w", newline="") as f:  # as if the run had died at episode 5,000
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(r for r in rows if int(r["episode"]) <= 5000)
    assert not bsuite_sweep.is_complete(out, "random", 1, "memory_len/0")
    third = bsuite_sweep.run(["bandit/0", "memory_len/0"], ["random", "qlearning"], [0, 1], out)
    assert (third["ran"], third["skipped"]) == (1, 7)
    assert bsuite_sweep.is_complete(out, "random", 1, "memory_len/0")


@pytest.mark.slow
def test_bsuites_analysis_scores_the_runs_into_a_table_and_plots(swept):
    out, _ = swept
    paths = bsuite_score.write_report(out)
    scores = pd.read_csv(paths["scores"])
    ids = scores[scores.level == "id"]
    assert set(ids.name) == {"bandit/0", "memory_len/0"} and len(ids) == 8
    assert ids.score.between(0, 1).all() and ids.finished.all()
    by = ids.groupby(["name", "agent"]).score.median()
    # memory_len/0 (one step of memory) is solved by the table and not by chance.
    assert by["memory_len/0", "qlearning"] > 0.9 > 0.1 > by["memory_len/0", "random"]
    text = paths["summary"].read_text()
    assert "| memory_len/0 |" in text and "seeds [0, 1]" in text
    assert paths["radar"].stat().st_size > 10_000 and paths["bar"].stat().st_size > 10_000
    assert "| memory_len/0 | 20,000, " in text  # steps and wall seconds of each id
    section = bsuite_score.doc_markdown(out, "becca bsuite bandit/0 memory_len/0")
    assert section.startswith("## bsuite\n\n`becca bsuite bandit/0 memory_len/0`: revision ")
    assert "### By capability" in section and "### Cost" in section


@pytest.mark.slow
def test_deep_seas_analysis_runs_under_pandas_2(tmp_path):
    """bsuite's deep_sea score calls Series.append, gone in pandas 2 (patched in one place)."""
    world = worlds.make(
        "bsuite:deep_sea/0", results_dir=str(bsuite_sweep.csv_dir(tmp_path, "random", 0))
    )
    world.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(2000):  # 200 episodes of size 10
        world.step(np.eye(2)[rng.integers(2)])
    df = bsuite_score.load(tmp_path)
    experiments, ids, tags = bsuite_score.score_runs(df)
    assert hasattr(pd.Series, "append")
    assert ids.score.tolist() == [0.0]  # random play finds no treasure
    assert experiments.finished.tolist() == [False]
    assert "exploration" in set(tags.dropna(subset=["score"]).tag)


def test_the_quick_set_and_bad_names():
    quick = bsuite_sweep.resolve_ids(["quick"])
    assert len(quick) == 30 and len(set(quick)) == 30
    assert {"memory_len/2", "memory_len/9", "memory_len/15", "deep_sea/0", "deep_sea/5"} <= set(
        quick
    )
    assert len(bsuite_sweep.resolve_ids(["full"])) == 468
    assert bsuite_sweep.resolve_ids(["catch/1, deep_sea", "catch/1"])[:2] == [
        "catch/1",
        "deep_sea/0",
    ]
    with pytest.raises(ValueError, match="expected 'experiment/index'"):
        bsuite_sweep.resolve_ids(["catch/99"])
    assert not bsuite_sweep.applies("qlearning", "cartpole/0")
    assert bsuite_sweep.applies("qlearning", "deep_sea/3") and bsuite_sweep.applies(
        "becca", "cartpole/0"
    )


def test_the_command_refuses_a_bad_id_in_one_line(tmp_path, capsys):
    assert main(["bsuite", "deep_sea/x", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("becca: error: unknown bsuite id 'deep_sea/x'") and "\n" not in err
    assert main(["bsuite", "bandit/0", "--agents", "sarsa", "--out", str(tmp_path)]) == 2
    assert "unknown agent 'sarsa'" in capsys.readouterr().err


@pytest.mark.slow
def test_dqn_learns_through_the_gymnasium_shim_on_bsuites_task(tmp_path):
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_checker import check_env

    from testbed.bsuite_sb3 import _gym_shim

    world = worlds.make("bsuite:catch/0", results_dir=str(tmp_path))
    world.reset(seed=0)
    seen = []
    env = _gym_shim()(world, seen.append)
    check_env(env, warn=False)
    model = DQN("MlpPolicy", env, learning_starts=50, seed=0, device="cpu")
    model.learn(total_timesteps=180)
    assert len(seen) >= 180 and sum(t.last() for t in seen) >= 20  # 9-step episodes
    assert bsuite_sweep.logged_episodes(tmp_path / "bsuite_id_-_catch-0.csv") >= 20
