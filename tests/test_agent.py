"""The whole agent: learning, determinism, save and load, bad input."""

import json

import numpy as np
import pytest

import becca
from becca import Agent, Config
from becca.relevance import Relevance
from helpers import population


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


def test_a_version_1_file_loads_with_the_behaviour_it_was_saved_with(tmp_path):
    """Version 1 files predate ``cause_action`` and ``attend_grouped_inputs``: their agents had a
    summed cause and left grouped inputs to their features, and load that way."""
    stream, rewards = _stream(4, 1200)
    old = Config(
        correlation_rate=0.02,
        cause_action="summed",
        attend_grouped_inputs=False,
        context="working_memory",
        coarse_weight=0.0,
        coarse_counts=False,
        relevance_predictive_z=Config().relevance_z,  # one bar for both tests before version 8
    )
    agent = Agent(6, 4, config=old, seed=9)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    path = tmp_path / "v1.npz"
    agent.save(path)
    config = {
        k: v
        for k, v in old.to_dict().items()
        if k
        not in (
            "cause_action",
            "attend_grouped_inputs",
            "context",
            "coarse_weight",
            "coarse_rate",
            "coarse_trace",
            "coarse_counts",
            "novelty_bonus",
        )
    }
    _rewrite_meta(path, version=1, config=config)
    loaded = Agent.load(path)
    assert loaded.config == old
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])
    _rewrite_meta(path, version=99)
    with pytest.raises(
        ValueError,
        match=r"v1.npz: BECCA agent file version 99, this code reads versions \[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19\]",
    ):
        Agent.load(path)


def test_a_version_3_file_loads_without_the_coarse_value_it_did_not_have(tmp_path):
    """Version 3 files predate the coarse-coded value: they hold no coarse state, and their
    agents chose by the pairs alone, so they load with ``coarse_weight=0``."""
    stream, rewards = _stream(5, 1200)
    agent = Agent(6, 4, config=Config(coarse_weight=0.0), seed=4)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    path = tmp_path / "v3.npz"
    agent.save(path)
    with np.load(path, allow_pickle=False) as archive:
        arrays = {n: archive[n] for n in archive.files if not n.startswith("rl.coarse.")}
    np.savez_compressed(path, **arrays)
    fields = ("coarse_weight", "coarse_rate", "coarse_trace", "coarse_counts")
    config = {k: v for k, v in agent.config.to_dict().items() if k not in fields}
    _rewrite_meta(path, version=3, config=config)
    loaded = Agent.load(path)
    assert loaded.config.coarse_weight == 0.0 and loaded.learner.coarse is None
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_4_file_loads_without_the_traces_it_did_not_have(tmp_path):
    """Version 4 files predate the coarse value's eligibility traces: they hold no traces, and
    their agents updated the last context only, so they load with ``coarse_trace=0``."""
    stream, rewards = _stream(6, 1200)
    agent = Agent(6, 4, config=Config(coarse_trace=0.0, coarse_counts=False), seed=5)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    assert agent.learner.coarse is not None
    path = tmp_path / "v4.npz"
    agent.save(path)
    _as_older_file(
        path,
        agent,
        4,
        fields=("coarse_trace", "coarse_counts"),
        arrays=("rl.coarse.trace", "rl.coarse.visits"),
    )
    loaded = Agent.load(path)
    assert loaded.config.coarse_trace == 0.0
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_an_agent_counting_in_the_conjunctions_saves_and_continues_exactly(tmp_path):
    """``coarse_count_code="conjunctions"`` is kept in the file with the visits summed in that
    code: the loaded agent counts as the saved one did and chooses the same actions."""
    # A population-coded random walk rewarded by its position: on it the two codes count
    # differently (agents with the one and the other choose differently on most late steps).
    rng = np.random.default_rng(8)
    walk = np.cumsum(rng.normal(0.0, 0.05, 1200)) % 2.0
    position = np.where(walk > 1.0, 2.0 - walk, walk)
    stream = population(position, bins=6)
    rewards = position - 0.5
    agents = {
        code: Agent(6, 4, config=Config(coarse_count_code=code), seed=7)
        for code in ("conjunctions", "code")
    }
    for agent in agents.values():
        for o, r in zip(stream[:600], rewards[:600]):
            agent.step(o, r)
    agent = agents["conjunctions"]
    assert agent.learner.coarse.visits.any()
    path = tmp_path / "conjunctions.npz"
    agent.save(path)
    loaded = Agent.load(path)
    assert loaded.config.coarse_count_code == "conjunctions"
    assert loaded.learner.coarse.count_code == "conjunctions"
    a = np.array([agent.step(o, r) for o, r in zip(stream[600:], rewards[600:])])
    b = np.array([loaded.step(o, r) for o, r in zip(stream[600:], rewards[600:])])
    c = np.array([agents["code"].step(o, r) for o, r in zip(stream[600:], rewards[600:])])
    np.testing.assert_array_equal(a, b)
    assert (a != c).any(axis=1).sum() > 100  # the stream does tell the codes apart


def test_a_version_5_file_loads_without_the_pseudo_counts_it_did_not_have(tmp_path):
    """Version 5 files predate the coarse value's pseudo-counts: they hold no visits, and their
    agents' optimism faded with the near pairs' counts only, so they load with
    ``coarse_counts=False``."""
    stream, rewards = _stream(7, 1200)
    agent = Agent(6, 4, config=Config(coarse_counts=False), seed=6)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    assert agent.learner.coarse is not None and not agent.learner.coarse.visits.any()
    path = tmp_path / "v5.npz"
    agent.save(path)
    _as_older_file(path, agent, 5, fields=("coarse_counts",), arrays=("rl.coarse.visits",))
    loaded = Agent.load(path)
    assert loaded.config.coarse_counts is False
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_6_file_loads_without_the_reward_potential_it_did_not_have(tmp_path):
    """Version 6 files predate the reward potential: they hold no reward regression, and their
    agents' coarse values had no shared part, so they load with ``reward_potential=0``."""
    stream, rewards = _stream(8, 1200)
    agent = Agent(6, 4, seed=7)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    path = tmp_path / "v6.npz"
    agent.save(path)
    with np.load(path, allow_pickle=False) as archive:
        names = ("rl.coarse.reward_weights", "rl.coarse.reward_moments")
        assert set(names) <= set(archive.files)
        arrays = {n: archive[n] for n in archive.files if n not in names}
    np.savez_compressed(path, **arrays)
    config = {k: v for k, v in agent.config.to_dict().items() if not k.startswith("reward_p")}
    _rewrite_meta(path, version=6, config=config)
    loaded = Agent.load(path)
    assert loaded.config.reward_potential == 0.0
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_7_file_loads_with_one_bar_for_both_relevance_tests(tmp_path):
    """Before version 8 the reward-predictive test had the controllability test's bar,
    ``relevance_z``; such a file loads with ``relevance_predictive_z`` set to its own
    relevance_z, the behaviour it was saved with."""
    stream, rewards = _stream(9, 1200)
    agent = Agent(6, 4, config=Config(relevance_z=2.5, relevance_predictive_z=2.5), seed=8)
    for o, r in zip(stream[:600], rewards[:600]):
        agent.step(o, r)
    path = tmp_path / "v7.npz"
    agent.save(path)
    _as_older_file(path, agent, 7, fields=("relevance_predictive_z",))
    loaded = Agent.load(path)
    assert loaded.config.relevance_predictive_z == 2.5
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_8_file_loads_with_the_level_test_and_no_change_moments(tmp_path):
    """Version 8 files have no ``relevance_predictive`` and no moments of the change test:
    their agents read levels, and load that way."""
    agent, stream, rewards = _half_run(Config(relevance_predictive="level"), 11, 10)
    path = tmp_path / "v8.npz"
    agent.save(path)
    names = [f"rl.relevance.{n}" for n in Relevance.SINCE_VERSION_9]
    with np.load(path, allow_pickle=False) as archive:
        assert set(names) <= set(archive.files)
    _as_older_file(path, agent, 8, fields=("relevance_predictive",), arrays=names)
    loaded = Agent.load(path)
    assert loaded.config.relevance_predictive == "level"
    assert not loaded.learner.relevance.change_moments.any()
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_9_file_loads_with_the_best_value_target(tmp_path):
    """Version 9 files have no ``value_target`` and ``coarse_target``: their agents bootstrapped
    from the best estimate, and load that way, whatever the defaults are now."""
    agent, stream, rewards = _half_run(Config(value_target="best"), 12, 12)
    path = tmp_path / "v9.npz"
    agent.save(path)
    _as_older_file(path, agent, 9, fields=("value_target", "coarse_target"))
    loaded = Agent.load(path)
    assert loaded.config.value_target == loaded.config.coarse_target == "best"
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_the_chosen_value_targets_survive_a_save(tmp_path):
    agent, stream, rewards = _half_run(
        Config(value_target="chosen", coarse_target="chosen"), 13, 13
    )
    agent.save(tmp_path / "chosen.npz")
    loaded = Agent.load(tmp_path / "chosen.npz")
    assert loaded.config.value_target == loaded.config.coarse_target == "chosen"
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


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
    with pytest.raises(ValueError, match="Config.planner must be one of"):
        Config(planner="magic")


def test_state_stays_within_the_caps_in_a_long_run():
    config = Config(
        max_features=20,
        max_groups=5,
        max_pairs=300,
        correlation_rate=0.02,
        context="working_memory",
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
    assert Config.paper().planner == "pair" and Config.paper().learner_inputs == "features"
    with pytest.raises(ValueError, match="unknown Config field"):
        Config.from_dict({"threshold5": 1})
    assert becca.Config is Config


@pytest.mark.parametrize("attend_grouped", [True, False])
def test_attention_takes_grouped_inputs_only_when_configured(attend_grouped):
    """Observation elements 0-2 always agree, so they form a group; whether attention may still
    pick them follows ``attend_grouped_inputs``, and the group's own features are attendable either way."""
    stream, rewards = _stream(4, 600)
    agent = Agent(
        6, 4, config=Config(correlation_rate=0.02, attend_grouped_inputs=attend_grouped), seed=9
    )
    for o, r in zip(stream, rewards):
        agent.step(o, r)
    fc = agent.feature_creator
    g, shared = next(
        (i, members) for i, members in enumerate(fc.groups) if {0, 1, 2} <= set(members.tolist())
    )
    attendable = agent._attendable()
    assert attendable.shape == (6 + agent.n_features,)
    assert (attendable[shared[shared < 6]] == attend_grouped).all()
    ungrouped = np.flatnonzero(fc.input_group[:6] < 0)
    assert ungrouped.size > 0 and attendable[ungrouped].all()
    own = 6 + np.flatnonzero(fc.feature_group[: agent.n_features] == g)
    assert own.size > 0 and attendable[own].all()


def test_a_version_10_file_loads_without_the_lookahead_it_did_not_have(tmp_path):
    """Version 10 files predate ``effect_lookahead``: they hold no reward effects and no
    one-time rewards, and load with the lookahead off."""
    agent, stream, rewards = _half_run(Config(), 14, 14)
    path = tmp_path / "v10.npz"
    agent.save(path)
    _as_older_file(
        path,
        agent,
        10,
        fields=("effect_lookahead",),
        arrays=("rl.reward_effect", "rl.one_time_reward"),
    )
    loaded = Agent.load(path)
    assert loaded.config.effect_lookahead == 0.0
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_11_file_loads_with_the_reward_kept_for_ever(tmp_path):
    """Version 11 files predate ``reward_persistence``: their potential and lookahead took a
    predicted reward to last for ever, and they hold no persistence moments."""
    agent, stream, rewards = _half_run(
        Config(effect_lookahead=1.0, reward_persistence="kept"), 15, 15
    )
    path = tmp_path / "v11.npz"
    agent.save(path)
    _as_older_file(
        path, agent, 11, fields=("reward_persistence",), arrays=("rl.coarse.persistence_moments",)
    )
    loaded = Agent.load(path)
    assert loaded.config.reward_persistence == "kept"
    assert not loaded.learner.coarse.persistence_moments.any()
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_12_file_loads_with_the_options_weighted_by_r2_itself(tmp_path):
    """Version 12 files predate ``reward_fit_floor``: their potential and lookahead were
    weighted by R^2 itself, with no floor."""
    agent, stream, rewards = _half_run(
        Config(reward_potential=0.5, effect_lookahead=1.0, reward_fit_floor=0.0), 16, 16
    )
    path = tmp_path / "v12.npz"
    agent.save(path)
    _as_older_file(path, agent, 12, fields=("reward_fit_floor",))
    loaded = Agent.load(path)
    assert loaded.config.reward_fit_floor == 0.0
    assert loaded.learner.coarse.fit_floor == 0.0
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


def test_a_version_14_file_loads_without_the_conjunction_model(tmp_path):
    """Version 14 files predate ``conjunction_effect`` and its model's weights: they load with
    the weight 0, no model, and continue as they would have."""
    agent, stream, rewards = _half_run(Config(conjunction_effect=0.0), 18, 18)
    path = tmp_path / "v14.npz"
    agent.save(path)
    _as_older_file(
        path, agent, 14, fields=("conjunction_effect",), arrays=("rl.conjunctions.theta",)
    )
    loaded = Agent.load(path)
    assert loaded.config.conjunction_effect == 0.0
    assert loaded.learner.conjunctions is None
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


@pytest.mark.parametrize(
    "version, config, seed, field, saved_with",
    [
        # Version 13 files predate ``lookahead_similarity``: their lookahead read the pairs
        # that predict, which None keeps.
        (13, Config(), 17, "lookahead_similarity", None),
        # Version 15 files predate ``conjunction_hold``: their model learned one step's
        # change, which 0 keeps.
        (15, Config(conjunction_effect=1.0), 20, "conjunction_hold", 0.0),
        # Version 16 files predate ``lookahead_pool_count``: a pooled lookahead took the
        # pooled pairs' mean alone, which None keeps.
        (16, Config(lookahead_similarity=0.75), 21, "lookahead_pool_count", None),
        # Version 17 files predate ``conjunction_baseline``: their model had no baseline, which
        # False keeps.
        (
            17,
            Config(conjunction_effect=1.0, conjunction_hold=0.9),
            22,
            "conjunction_baseline",
            False,
        ),
        # Version 18 files predate ``conjunction_coverage``: their model's prediction counted
        # whole, which False keeps.
        (18, Config(conjunction_effect=1.0), 23, "conjunction_coverage", False),
    ],
)
def test_an_older_file_loads_with_the_value_of_a_field_it_predates(
    tmp_path, version, config, seed, field, saved_with
):
    # Such a file was written before the field, with the behaviour it now loads with.
    agent, stream, rewards = _half_run(config.replace(**{field: saved_with}), seed, seed)
    path = tmp_path / f"v{version}.npz"
    agent.save(path)
    _as_older_file(path, agent, version, fields=(field,))
    loaded = Agent.load(path)
    assert getattr(loaded.config, field) == saved_with
    _assert_continue_alike(agent, loaded, stream[600:], rewards[600:])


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
