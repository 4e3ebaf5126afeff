"""Relevance (becca/relevance.py) and the general learner's contexts (becca/contexts.py): hand-made streams whose answer is known."""

import numpy as np
import pytest

from becca import Agent, Config
from becca.relevance import Relevance


def _relevance(n_inputs, n_slots=3):
    return Relevance(n_inputs, n_slots, z=3.0, rate=1e-3, interval=100)


def test_the_input_that_predicts_reward_is_relevant_and_coin_flips_are_not():
    rng = np.random.default_rng(0)
    relevance = _relevance(21)
    previous = rng.integers(0, 2, 21).astype(float)
    for _ in range(3000):
        slot = int(rng.integers(3))
        reward = 1.0 if previous[0] == 1 and slot == 1 else 0.0  # input 0 and action 1 pay
        current = rng.integers(0, 2, 21).astype(float)
        relevance.update(previous, current, slot, reward)
        previous = current
    weights = relevance.recompute()
    assert weights[0] == 1.0
    assert (weights[1:] == 0.0).all(), weights[1:]


def test_an_input_the_actions_change_is_relevant_and_one_that_changes_alone_is_not():
    rng = np.random.default_rng(1)
    relevance = _relevance(3)
    previous = np.zeros(3)
    for _ in range(3000):
        slot = int(rng.integers(3))
        current = previous.copy()
        if slot == 2:  # action 2 toggles input 0; inputs 1 and 2 flip coins on their own
            current[0] = 1.0 - current[0]
        current[1:] = rng.integers(0, 2, 2)
        relevance.update(previous, current, slot, 0.0)
        previous = current
    weights = relevance.recompute()
    assert weights[0] == 1.0 and relevance.controllable[0] > 10 * relevance.controllable[1:].max()
    assert (weights[1:] == 0.0).all()


def test_inputs_that_never_vary_have_no_weight():
    relevance = _relevance(4)
    assert (relevance.recompute() == 0).all()  # nothing seen yet
    for t in range(500):
        relevance.update(np.full(4, 0.5), np.full(4, 0.5), t % 3, float(t % 2))
    assert (relevance.recompute() == 0).all()


def _noisy_grid(agent, steps, n_distractors, seed):
    """A 3-cell ring, +-1 steps, the middle cell pays, plus coin-flip sensors."""
    rng = np.random.default_rng(seed)
    cell, reward, total = 0, 0.0, []
    for _ in range(steps):
        observation = np.concatenate([np.eye(3)[cell], rng.integers(0, 2, n_distractors)])
        action = agent.step(observation, reward)
        cell = (cell + (1 if action[0] > 0.5 else 0) - (1 if action[1] > 0.5 else 0)) % 3
        reward = 1.0 if cell == 1 else -1.0
        total.append(reward)
    return np.mean(total[steps // 2 :])


@pytest.mark.slow
def test_an_agent_with_relevant_contexts_ignores_distractors_and_keeps_a_small_model():
    agent = Agent(3 + 24, 2, seed=0)
    assert _noisy_grid(agent, 4000, 24, seed=0) > 0.8
    weights = agent.relevance()
    assert weights["observation"][:3].min() > 0.5 and weights["observation"][3:].max() < 0.5
    assert agent.n_pairs < 200
    # The paper's learner, whose contexts are whole working memories.
    paper = Agent(3 + 24, 2, seed=0, config=Config.paper())
    assert _noisy_grid(paper, 4000, 24, seed=0) < 0.5


@pytest.mark.slow
def test_relevance_state_round_trips_through_a_file(tmp_path):
    agent = Agent(3 + 8, 2, seed=3)
    _noisy_grid(agent, 700, 8, seed=1)
    agent.save(tmp_path / "a.npz")
    loaded = Agent.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(agent.learner.context_weights, loaded.learner.context_weights)
    for name in ("change_mean", "input_reward", "lag"):
        np.testing.assert_array_equal(
            getattr(agent.learner.relevance, name), getattr(loaded.learner.relevance, name)
        )
    np.testing.assert_array_equal(
        agent.learner.model.cause_norm[: agent.n_pairs],
        loaded.learner.model.cause_norm[: loaded.n_pairs],
    )
    rng = np.random.default_rng(5)
    for _ in range(300):
        o = np.concatenate([np.eye(3)[rng.integers(3)], rng.integers(0, 2, 8)])
        r = float(rng.uniform(-1, 1))
        np.testing.assert_array_equal(agent.step(o, r), loaded.step(o, r))


@pytest.mark.slow
def test_a_drifting_sensor_is_not_taken_for_a_predictor_of_a_slowly_varying_reward():
    """Two random walks correlate by chance far beyond what independent samples allow; the
    test counts their samples as the effective sample size of two autocorrelated series."""
    rng = np.random.default_rng(4)
    relevance = _relevance(2)
    drift, reward_level, previous = 0.5, 0.0, np.array([0.5, 0.0])
    hits = 0
    for t in range(20_000):
        drift = float(np.clip(drift + rng.normal(0, 0.02), 0, 1))
        reward_level = float(np.clip(reward_level + rng.normal(0, 0.02), -1, 1))
        current = np.array([drift, float(rng.integers(2))])
        relevance.update(previous, current, int(rng.integers(3)), reward_level)
        previous = current
        if t % 100 == 99:
            hits += relevance.recompute()[0] > 0
    assert relevance.independence()[0] < 0.1
    assert hits <= 10, f"the drifting sensor counted as relevant at {hits} of 200 recomputations"


def _relevant_learner(**changes):
    from becca.agent import make_learner

    rl = make_learner(6, 2, Config(**changes), np.random.default_rng(0))
    rl.width = 6
    rl.context_weights[:] = 1.0
    return rl


def _centre(rl, centre):
    rl.contexts.centre[:] = centre
    rl.contexts.refresh()


def test_centring_tells_apart_two_views_that_raw_cosine_calls_the_same():
    """Pixels with their complements: two different views are 0.9+ alike raw, unlike centred."""
    a = np.array([0.9, 0.6, 0.3, 0.1, 0.4, 0.7])  # three pixels, then their complements
    b = np.array([0.6, 0.9, 0.3, 0.4, 0.1, 0.7])
    assert a @ b / (np.linalg.norm(a) * np.linalg.norm(b)) > 0.9
    for centred, expected_pairs in ((True, 2), (False, 1)):
        rl = _relevant_learner()
        _centre(rl, np.full(6, 0.5) if centred else np.zeros(6))  # the mean, or raw cosines
        rl.update_model(0, a, effect=0)
        rl.update_model(0, b, effect=0)
        assert rl.n_pairs == expected_pairs, centred


@pytest.mark.slow
def test_created_features_count_in_contexts_by_their_factor():
    """A stream with a pair of always-equal coin sensors, so that the feature creator groups
    them and makes features; their weight in the contexts is the factor x their relevance."""
    rng = np.random.default_rng(2)
    for factor in (0.0, 1.0):
        agent = Agent(
            5, 2, seed=2, config=Config(feature_context_weight=factor, correlation_rate=0.02)
        )
        reward = 0.0
        for _ in range(2000):
            coin = float(rng.integers(2))
            action = agent.step(np.array([coin, coin, 1 - coin, 1 - coin, 0.5]), reward)
            reward = 1.0 if action[0] == coin else 0.0  # the coins say which action pays
        rl, p, nf = agent.learner, agent._primitive, agent.n_features
        assert nf > 0
        np.testing.assert_allclose(
            rl.context_weights[p : p + nf], factor * rl.relevance.weights[p : p + nf]
        )
        assert factor == 0.0 or rl.context_weights[p : p + nf].max() > 0


@pytest.mark.slow
def test_the_model_update_reuses_the_predictions_similarities_and_does_what_a_fresh_one_does():
    """The next step's model update takes its cause's similarities from the last prediction
    (the cause is that prediction's context); dropped when the weights change or pairs are
    evicted, it must choose the pairs a fresh measurement chooses."""

    def run(fresh):
        config = Config(relevance_interval=7, max_pairs=60, similarity_threshold=0.99)
        agent = Agent(2 + 10, 2, seed=0, config=config)
        rng = np.random.default_rng(1)
        x, reused, actions = 0.2, 0, []
        for _ in range(1500):  # a position the actions move, and coin flips
            observation = np.concatenate([[x, 1.0 - x], rng.random(10)])
            if fresh:
                agent.learner._context_to_pairs = None
            reused += agent.learner._context_to_pairs is not None
            action = agent.step(observation, 1.0 - 2.0 * abs(x - 0.7))
            actions.append(action.copy())
            x = float(np.clip(x + 0.07 * (action[0] - action[1]) + rng.normal(0, 0.02), 0, 1))
        return np.array(actions), agent.learner.model.count[: agent.n_pairs].copy(), reused

    actions, counts, reused = run(fresh=False)
    fresh_actions, fresh_counts, _ = run(fresh=True)
    assert reused > 1000  # the similarities were reused on most steps
    assert counts.size == 60  # the model filled, so pairs were evicted and replaced
    np.testing.assert_array_equal(actions, fresh_actions)
    np.testing.assert_array_equal(counts, fresh_counts)


@pytest.mark.slow
def test_the_similarity_to_every_pair_is_the_cosine_of_the_weighted_centred_contexts(tmp_path):
    """The similarity a step computes from the weighted inputs' rows (``weighted_rows``) and the
    per-pair terms equals its definition, the cosine of [w (x - m), bias] with [w (c - m), bias],
    while the weights change, pairs are added past the first allocation and evicted when the
    model is full, and after a save and load."""

    def definition(rl):
        width = rl.width
        w, m = rl.context_weights[:width], rl.contexts.centre[:width]
        x = rl.working_memory[:width]
        causes = rl.model.cause_working_memory[:width, : rl.n_pairs].astype(np.float64)
        bias = rl.config.context_bias
        u = np.append(w * (x - m), bias)
        v = np.vstack([w[:, None] * (causes - m[:, None]), np.full(rl.n_pairs, bias)])
        return u @ v / (np.linalg.norm(u) * np.linalg.norm(v, axis=0))

    # The check needs more than one set of weights: halfway through, the random input that
    # pays changes, and which inputs are relevant moves with it.
    config = Config(relevance_interval=50, max_pairs=300, similarity_threshold=0.999)
    agent = Agent(2 + 10, 2, seed=0, config=config)
    rl = agent.learner
    rng = np.random.default_rng(1)
    x, checked, weighted, reward = 0.2, 0, set(), 0.0
    for t in range(6000):  # a position the actions move, and random inputs, one of which pays
        paying = 2 if t < 3000 else 3
        observation = np.concatenate([[x, 1.0 - x], rng.random(10)])
        action = agent.step(observation, reward)
        reward = 0.5 - abs(x - 0.7) + 0.5 * observation[paying]
        x = float(np.clip(x + 0.07 * (action[0] - action[1]) + rng.normal(0, 0.02), 0, 1))
        if t % 97 == 0 and rl.n_pairs:
            np.testing.assert_allclose(
                rl.contexts.similarity(rl.working_memory[: rl.width]), definition(rl), atol=1e-4
            )
            checked += 1
            weighted.add(tuple(rl.contexts.weighted_rows))
    assert checked > 50 and len(weighted) > 1  # checked under more than one set of weights
    assert rl.n_pairs == 300 and rl.model.capacity > 256  # grew past the first allocation
    agent.save(tmp_path / "a.npz")
    loaded = Agent.load(tmp_path / "a.npz").learner
    np.testing.assert_array_equal(loaded.contexts.weighted_rows, rl.contexts.weighted_rows)
    np.testing.assert_array_equal(
        loaded.contexts.similarity(loaded.working_memory[: loaded.width]),
        rl.contexts.similarity(rl.working_memory[: rl.width]),
    )


def test_the_moments_follow_inputs_that_grow_between_steps():
    """Vectors may grow up to n_inputs (the learner's features are made as it goes): the
    moments over all steps are the running means of what each input was seen to be."""
    rng = np.random.default_rng(7)
    relevance = _relevance(6)
    stream = rng.random((10, 6))
    for t in range(1, 10):
        n = 4 if t < 5 else 6
        relevance.update(stream[t - 1, :n], stream[t, :n], int(rng.integers(3)), 0.0)
    np.testing.assert_allclose(relevance.mean[:4], stream[1:, :4].mean(axis=0))
    mean5 = 0.0
    for t in range(5, 10):  # input 5 exists from step 5 on; the rate is 1 / (steps so far)
        mean5 += (stream[t, 5] - mean5) / t
    np.testing.assert_allclose(relevance.mean[5], mean5)
    np.testing.assert_allclose(relevance.square[:4], (stream[1:, :4] ** 2).mean(axis=0))
