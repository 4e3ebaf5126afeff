"""The whole agent: learning, determinism, save and load, bad input."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import becca
from becca import Agent, Config


def contextual_bandit(agent, steps, seed):
    """Three contexts; the rewarded action is the one with the context's index."""
    rng = np.random.default_rng(seed)
    context, reward, rewards = int(rng.integers(3)), 0.0, []
    for _ in range(steps):
        action = agent.step(np.eye(3)[context], reward)
        reward = 1.0 if action.max() > 0 and int(action.argmax()) == context else 0.0
        rewards.append(reward)
        context = int(rng.integers(3))
    return np.array(rewards)


def test_agent_senses_observation_and_previous_action():
    agent = Agent(50, 8, seed=0)
    assert agent.feature_creator.n_sensed == 58
    agent.step(np.full(50, 0.5), 0.0)
    action = agent.step(np.full(50, 0.25), 0.0)
    np.testing.assert_array_equal(
        agent.feature_creator.input[:58],
        np.concatenate([np.full(50, 0.25), agent.feature_creator.input[50:58]]),
    )
    assert action.shape == (8,) and ((action == 0) | (action == 1)).all() and action.sum() <= 1


@pytest.mark.slow
def test_agent_learns_a_contextual_bandit_far_better_than_chance():
    """Over ten seeds every run is far better than chance, and most solve all three contexts.
    Not every one does: in 6 runs of 20 (docs/notebook/experiments.md, "a contextual bandit left on a
    wrong action") one context stays on a wrong action whose value, kept fresh by being taken,
    is above the right action's stale value and its bonus."""
    last_half = np.array(
        [contextual_bandit(Agent(3, 3, seed=seed), 3000, seed)[1500:].mean() for seed in range(10)]
    )
    chance = 1 / 4  # one of three actions or none, uniformly
    assert (last_half > 0.6).all() and 0.6 > 2 * chance
    assert (last_half > 0.95).sum() >= 8, last_half


@pytest.mark.slow
def test_same_seed_same_actions_bit_for_bit():
    rng = np.random.default_rng(3)
    stream = rng.random((600, 6))
    rewards = rng.uniform(-1, 1, 600)
    runs = []
    for seed in (5, 5, 6):
        agent = Agent(6, 4, seed=seed)
        runs.append(np.array([agent.step(o, r) for o, r in zip(stream, rewards)]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def _stream(seed, steps, n=6):
    rng = np.random.default_rng(seed)
    shared = rng.integers(0, 2, (steps, 1))
    return np.hstack([np.repeat(shared, 3, axis=1), rng.integers(0, 2, (steps, n - 3))]).astype(
        float
    ), rng.uniform(-1, 1, steps)


@pytest.mark.slow
def test_save_and_load_continue_exactly(tmp_path):
    stream, rewards = _stream(4, 1200)
    agent = Agent(6, 4, config=Config(correlation_rate=0.02), seed=9)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    assert agent.n_groups > 0 and agent.n_features > 0 and agent.n_pairs > 0
    agent.save(tmp_path / "agent.npz")
    loaded = Agent.load(tmp_path / "agent.npz")
    assert loaded.config == agent.config and loaded.summary() == agent.summary()
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])
    np.testing.assert_array_equal(agent.learner.reward_map, loaded.learner.reward_map)
    np.testing.assert_array_equal(
        agent.feature_creator.coactivity, loaded.feature_creator.coactivity
    )


def _assert_continue_alike(agent, loaded, stream, rewards):
    """The saved agent and the loaded one choose the same actions on the rest of the stream."""
    a = np.array([agent.step(o, r) for o, r in zip(stream, rewards)])
    b = np.array([loaded.step(o, r) for o, r in zip(stream, rewards)])
    np.testing.assert_array_equal(a, b)


def _rewrite_meta(path, **changes):
    """Rewrite the metadata of an agent file in place (as an older or foreign writer would have)."""
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    meta = json.loads(str(arrays["meta"]))
    meta.update(changes)
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez_compressed(path, **arrays)


def _as_older_file(path, agent, version, fields=(), arrays=()):
    """Rewrite ``agent``'s file at ``path`` as a file of ``version`` would be: without the Config
    ``fields`` and the state ``arrays`` that version did not have."""
    with np.load(path, allow_pickle=False) as archive:
        kept = {name: archive[name] for name in archive.files if name not in arrays}
    np.savez_compressed(path, **kept)
    config = {k: v for k, v in agent.config.to_dict().items() if k not in fields}
    _rewrite_meta(path, version=version, config=config)


def _half_run(config, seed, stream_seed):
    """An agent (6 inputs, 4 actions) after the first 600 steps of stream ``stream_seed``, and
    that stream's 1,200 observations and rewards."""
    stream, rewards = _stream(stream_seed, 1200)
    agent = Agent(6, 4, config=config, seed=seed)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    return agent, stream, rewards


def test_a_crash_while_saving_leaves_the_previous_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "agent.npz"
    agent = Agent(3, 2, seed=0)
    agent.step(np.ones(3), 0.0)
    agent.save(path)
    before = path.read_bytes()

    def crash(file, **arrays):
        file.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", crash)
    agent.step(np.zeros(3), 0.0)
    with pytest.raises(OSError, match="disk full"):
        agent.save(path)
    assert path.read_bytes() == before
    assert list(tmp_path.iterdir()) == [path], "the partial temporary file was removed"
    monkeypatch.undo()
    assert Agent.load(path).steps == 1


def test_bad_files_give_clear_errors_naming_the_file(tmp_path):
    good = tmp_path / "good.npz"
    Agent(3, 2, seed=0).save(good)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    text = tmp_path / "notes.npz"
    text.write_text("hello")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weights=np.ones(3))
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, meta=np.array([{"format": "becca-agent"}], dtype=object))
    for path in (truncated, text, foreign, pickled):
        with pytest.raises(ValueError, match=path.name):
            Agent.load(path)
    with pytest.raises(FileNotFoundError):
        Agent.load(tmp_path / "missing.npz")


def _state(agent):
    arrays = {f"fc.{k}": v.copy() for k, v in agent.feature_creator.state_arrays().items()}
    arrays.update({f"rl.{k}": v.copy() for k, v in agent.learner.state_arrays().items()})
    arrays["rng"] = str(agent.rng.bit_generator.state)
    arrays["steps"] = agent.steps
    return arrays


@pytest.mark.parametrize(
    "observation, reward, message",
    [
        (np.ones(3), 0.0, "length 4"),
        (np.array([0.1, np.nan, 0.2, 0.3]), 0.0, "element 1 is nan"),
        (np.array([0.1, 0.2, np.inf, 0.3]), 0.0, "element 2 is inf"),
        (
            np.array([0.1, 0.2, 0.3, 1.5]),
            0.0,
            r"element 3 is 1.5, outside the expected range \[0.0, 1.0\]",
        ),
        (np.array([-0.1, 0.2, 0.3, 0.4]), 0.0, "element 0"),
        (["a", "b", "c", "d"], 0.0, "non-numeric"),
        (np.full(4, 0.5), float("nan"), "reward: got nan"),
        (np.full(4, 0.5), 1.5, r"reward: got 1.5, outside the expected range \[-1.0, 1.0\]"),
        (np.full(4, 0.5), "high", "reward: expected a number"),
        (np.full(4, 0.5), None, "reward: expected a number"),
    ],
)
def test_bad_input_is_rejected_and_leaves_the_agent_untouched(observation, reward, message):
    agent = Agent(4, 2, seed=1)
    stream, rewards = _stream(2, 300, n=4)
    for o, r in zip(stream, rewards):
        agent.step(o, r)
    before = _state(agent)
    with pytest.raises(ValueError, match=message):
        agent.step(observation, reward)
    after = _state(agent)
    assert before.keys() == after.keys()
    for key in before:
        np.testing.assert_array_equal(before[key], after[key], err_msg=key)


def test_bad_construction_arguments():
    with pytest.raises(ValueError, match="n_observations must be a positive integer"):
        Agent(0, 2)
    with pytest.raises(ValueError, match="config must be a becca.Config"):
        Agent(2, 2, config={"exploration": 0.1})
    with pytest.raises(ValueError, match=r"Config.exploration must be a number in \[0.0, 1.0\]"):
        Config(exploration=1.5)
    with pytest.raises(ValueError, match="Config.learner must be one of"):
        Config(learner="magic")


@pytest.mark.slow
def test_state_stays_within_the_caps_in_a_long_run():
    config = Config.paper().replace(
        max_features=20, max_groups=5, max_pairs=300, correlation_rate=0.02
    )
    agent = Agent(10, 4, config=config, seed=0)
    rng = np.random.default_rng(0)
    for _t in range(
        5000
    ):  # a random position among 8 (many contexts) and a coin seen twice (a group)
        coin = float(rng.integers(2))
        observation = np.concatenate([np.eye(8)[rng.integers(8)], [coin, coin]])
        agent.step(observation, float(rng.uniform(-1, 1)))
    assert agent.n_features <= 20 and agent.n_groups <= 5 and agent.n_pairs <= 300
    assert agent.n_pairs == 300, "the stream is rich enough to fill the model"


def test_introspection():
    agent = Agent(6, 4, config=Config(correlation_rate=0.02), seed=0)
    stream, rewards = _stream(1, 800)
    for o, r in zip(stream, rewards):
        agent.step(o, r)
    assert agent.n_groups == len(agent.groups) and agent.n_features == len(agent.feature_vectors())
    assert all(v.shape == (10 + agent.n_features,) for v in agent.feature_vectors())
    assert agent.expected_reward_per_feature().shape == (agent.n_features,)
    pairs = agent.model_pairs()
    assert pairs["count"].shape == (agent.n_pairs,) and (pairs["count"] >= 1).all()
    assert agent.working_memory.shape == (6 + agent.n_features,)
    assert agent.feature_activity.shape == (agent.n_features,)


def test_config_round_trips_and_paper_preset_differs():
    assert Config.from_dict(Config().to_dict()) == Config()
    assert Config.paper().learner == "paper" and Config().learner == "general"
    assert Config.paper() != Config()
    with pytest.raises(ValueError, match="unknown Config field"):
        Config.from_dict({"threshold5": 1})
    assert becca.Config is Config


def test_a_file_with_a_conjunction_model_of_the_wrong_shape_is_refused(tmp_path):
    agent, _, _ = _half_run(Config(conjunction_effect=1.0), 19, 19)
    path = tmp_path / "conjunctions.npz"
    agent.save(path)
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    arrays["rl.conjunctions.theta"] = arrays["rl.conjunctions.theta"][:100]
    np.savez_compressed(path, **arrays)
    with pytest.raises(ValueError, match="rl.conjunctions.theta"):
        Agent.load(path)


DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("kind", ["default", "paper"])
def test_a_version_19_file_of_the_last_release_loads_with_its_whole_state(kind, tmp_path):
    """tests/data/agent-v19-grid_1D-*.npz were saved by the release before file version 20
    (commit 17ac742, grid_1D, 1,500 steps). Each loads with the composition its switches name
    and every array it held; saved again (version 20), it holds the same state."""
    path = DATA / f"agent-v19-grid_1D-{kind}.npz"
    agent = Agent.load(path)
    assert agent.config.learner == ("general" if kind == "default" else "paper")
    agent.save(tmp_path / "v20.npz")
    with np.load(path) as old, np.load(tmp_path / "v20.npz") as new:
        shared = (set(old.files) & set(new.files)) - {"meta"}
        assert len(shared) > 20
        for name in shared:
            np.testing.assert_array_equal(new[name], old[name], err_msg=name)
        assert set(new.files) - set(old.files) == set()


def test_the_paper_learner_continues_a_version_19_file_as_the_last_release_did():
    """The paper's learner is unchanged since file version 19: after loading, it takes the
    actions that release took on a fixed stream (agent-v19-grid_1D-actions.npz)."""
    agent = Agent.load(DATA / "agent-v19-grid_1D-paper.npz")
    expected = np.load(DATA / "agent-v19-grid_1D-actions.npz")["paper"]
    rng = np.random.default_rng(0)
    taken = []
    for _ in range(expected.size):
        o = (rng.random(agent.n_observations) < 0.3).astype(float)
        a = agent.step(o, float(rng.uniform(-1, 1)))
        taken.append(int(a.argmax()) if a.any() else -1)
    np.testing.assert_array_equal(taken, expected)


def _old_config(**changes):
    """The config of a version-19 file saved by the last release's default agent."""
    with np.load(DATA / "agent-v19-grid_1D-default.npz", allow_pickle=False) as archive:
        config = json.loads(str(archive["meta"]))["config"]
    return {**config, **changes}


@pytest.mark.parametrize(
    "version, changes, field",
    [
        (19, {"value_target": "best"}, "config.value_target"),
        (19, {"cause_action": "summed"}, "config.cause_action"),
        (19, {"relevance_predictive": "change"}, "config.relevance_predictive"),
        (19, {"lookahead_similarity": None}, "config.lookahead_similarity"),
        (19, {"relevance_predictive_z": 5.0}, "config.relevance_predictive_z"),
        (13, {}, "config.lookahead_similarity"),  # before 14: the unpooled lookahead
        (11, {}, "config.reward_persistence"),  # before 12: a predicted reward kept for ever
    ],
)
def test_an_older_file_whose_agent_ran_a_retired_mechanism_is_refused_naming_it(
    tmp_path, version, changes, field
):
    path = tmp_path / "old.npz"
    shutil.copy(DATA / "agent-v19-grid_1D-default.npz", path)
    # A file of an older version lacks the fields added since, which load as they were then.
    added_since = {12: "reward_persistence", 13: "reward_fit_floor", 14: "lookahead_similarity"}
    lacks = {name for since, name in added_since.items() if version < since}
    config = {k: v for k, v in _old_config(**changes).items() if k not in lacks}
    _rewrite_meta(path, version=version, config=config)
    with pytest.raises(ValueError, match=rf"old.npz: agent file field '{field}' is .*no longer"):
        Agent.load(path)


def test_a_retired_setting_that_did_nothing_while_its_part_was_off_upgrades(tmp_path):
    """An agent whose conjunction model was off ran the same whatever its baseline switch said,
    so a file with conjunction_effect 0 and the retired conjunction_baseline False loads."""
    path = tmp_path / "old.npz"
    shutil.copy(DATA / "agent-v19-grid_1D-default.npz", path)
    with np.load(path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    arrays["rl.conjunctions.theta"] = np.zeros((0, 0))
    np.savez_compressed(path, **arrays)
    config = _old_config(conjunction_effect=0.0, conjunction_baseline=False)
    _rewrite_meta(path, config=config)
    loaded = Agent.load(path)
    assert loaded.config.conjunction_effect == 0.0 and loaded.learner.conjunctions is None
