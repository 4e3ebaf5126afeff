"""The pairs' lookahead (``Config.effect_lookahead``) on a stream whose answer is known."""

import numpy as np
import pytest

from becca import Agent, Config

POSITIONS = 8
COST = 0.2


def _ladder(config, steps, seed=0):
    """An agent after ``steps`` steps on a ladder of ``POSITIONS`` rungs (:func:`_climb`)."""
    agent = Agent(POSITIONS, 2, config=config, seed=seed)
    _climb(agent, steps)
    return agent


def _climb(agent, steps, rung=0, reward=0.0):
    """Run ``agent`` on the ladder: its rung observed one-hot; action 0 climbs, action 1
    descends, idling stays; the reward is the rung's height in [0, 1], lasting, minus ``COST``
    for each move. Returns the actions taken and the last rung and reward."""
    actions = []
    for _ in range(steps):
        action = agent.step(np.eye(POSITIONS)[rung], reward)
        moved = bool(action.any())
        if moved:
            rung = int(np.clip(rung + (1 if action[0] else -1), 0, POSITIONS - 1))
        reward = rung / (POSITIONS - 1) - COST * moved
        actions.append(action)
    return np.array(actions), rung, reward


@pytest.mark.slow
def test_climbing_pairs_raise_the_predicted_reward_and_moving_costs_once():
    # Random actions (exploration 1) visit every rung, so the known answer is learned everywhere.
    learner = _ladder(Config(effect_lookahead=1.0, exploration=1.0), 4000).learner
    assert learner.coarse.reward_fit() > 0.8
    n = learner.n_pairs
    effect, action = learner.model.reward_effect[:n], learner.model.cause_action[:n]
    climbs, descents, idles = effect[action == 0], effect[action == 1], effect[action == -1]
    assert climbs.size and descents.size and idles.size
    # r_hat of a rung is the mean reward of the next step under random actions: the rung's
    # height (the neighbours' +-1/7 cancel) inside the ladder, so a climb raises it by 1/7
    # there and by 2/21 to or from an end rung (where one move is blocked); a descent lowers
    # it as much; idling keeps it.
    assert 2 / 21 - 0.02 < np.median(climbs) < 1 / 7 + 0.02
    assert -1 / 7 - 0.02 < np.median(descents) < -2 / 21 + 0.02
    assert np.abs(idles).max() < 1e-3
    # Beyond r_hat, idling brings back the mean cost of a step (2/3 COST), a climb the 1/7 it
    # gains less the third of COST it pays above that mean, a descent the 1/7 it loses more.
    assert learner.lookahead.one_time_reward[0] - learner.lookahead.one_time_reward[
        1:
    ] == pytest.approx([COST - 1 / 7, COST + 1 / 7], abs=0.05)


def test_with_both_options_off_nothing_is_learned_for_it():
    learner = _ladder(Config(reward_potential=0.0, effect_lookahead=0.0), 1500).learner
    assert not learner.model.reward_effect[: learner.n_pairs].any()
    assert learner.lookahead is None and not learner._lookahead.any()
    assert not learner.coarse.reward_weights.any()  # no reward regression without a use
    assert not learner.coarse.persistence_moments.any()


def test_without_the_coarse_value_the_lookahead_does_nothing():
    """The lookahead steers the coarse value's choice: with no coarse value (coarse_weight 0)
    an agent chooses what it does with the lookahead off, and learns no reward effect."""
    runs = []
    for lookahead in (1.0, 0.0):
        config = Config(effect_lookahead=lookahead, coarse_weight=0.0)
        agent = Agent(POSITIONS, 2, config=config, seed=1)
        runs.append((agent, _climb(agent, 800)[0]))
    (on, on_actions), (_, off_actions) = runs
    assert on.learner.coarse is None
    assert not on.learner.model.reward_effect[: on.learner.n_pairs].any()
    np.testing.assert_array_equal(on_actions, off_actions)


def test_a_lookahead_out_of_range_is_refused():
    with pytest.raises(ValueError, match="Config.effect_lookahead must be a number in"):
        Config(effect_lookahead=1.5)


@pytest.mark.slow
def test_the_lookahead_survives_a_save(tmp_path):
    agent = Agent(POSITIONS, 2, config=Config(effect_lookahead=1.0), seed=3)
    _, rung, reward = _climb(agent, 1500)
    assert agent.learner.model.reward_effect[: agent.learner.n_pairs].any()
    agent.save(tmp_path / "lookahead.npz")
    loaded = Agent.load(tmp_path / "lookahead.npz")
    np.testing.assert_array_equal(
        loaded.learner.model.reward_effect, agent.learner.model.reward_effect
    )
    np.testing.assert_array_equal(
        loaded.learner.lookahead.one_time_reward, agent.learner.lookahead.one_time_reward
    )
    moments = agent.learner.coarse.persistence_moments
    assert moments.any()
    np.testing.assert_array_equal(loaded.learner.coarse.persistence_moments, moments)
    np.testing.assert_array_equal(
        _climb(agent, 500, rung, reward)[0], _climb(loaded, 500, rung, reward)[0]
    )


def _cliff(agent, steps):
    """Run ``agent`` on a cliff: the ladder's rungs and moves, no reward but -1 for stepping up
    from the top rung, which restarts at the middle rung; the observation that arrives with
    the -1 is the middle rung's (as CartPole's fall arrives with the next episode's first
    observation). Returns each rung's r_hat over the second half of the steps."""
    start, top = POSITIONS // 2, POSITIONS - 1
    rung, reward, predicted = start, 0.0, [[] for _ in range(POSITIONS)]
    for step in range(steps):
        action = agent.step(np.eye(POSITIONS)[rung], reward)
        learner = agent.learner
        if step >= steps // 2:
            predicted[rung].append(learner.coarse.predicted_reward(learner._phi))
        reward = 0.0
        if action[0] and rung == top:
            rung, reward = start, -1.0
        elif action.any():
            rung = int(np.clip(rung + (1 if action[0] else -1), 0, top))
    return np.array([np.mean(p) for p in predicted])


@pytest.mark.slow
def test_the_predicted_reward_is_that_of_the_step_a_context_leads_to():
    # r_hat must put the cliff's -1 at the top, not at the start it arrives with.
    agent = Agent(POSITIONS, 2, config=Config(effect_lookahead=1.0, exploration=1.0), seed=1)
    r_hat = _cliff(agent, 4000)
    top = POSITIONS - 1
    # From the top a third of the random actions fall; from anywhere else none does.
    assert r_hat[top] == pytest.approx(-1 / 3, abs=0.1)
    assert np.abs(np.delete(r_hat, top)).max() < 0.05


@pytest.mark.slow
def test_a_predicted_reward_lasts_as_long_as_it_has_been_seen_to():
    # On the ladder a rung's reward is held as long as the agent stays near it: r_hat changes
    # by a seventh a step, and most of a departure from its mean is left a step later. On the
    # cliff the -1 predicted at the top is left only while the agent idles there (a third of
    # the random actions); the other two thirds go down or fall back to the start, where
    # nothing is predicted.
    config = Config(effect_lookahead=1.0, exploration=1.0)
    for seed in range(3):
        ladder = _ladder(config, 4000, seed).learner.coarse
        assert ladder.persistence() > 0.9 and ladder.lasting_horizon() > 6.0
        cliff = Agent(POSITIONS, 2, config=config, seed=seed)
        _cliff(cliff, 4000)
        assert 0.1 < cliff.learner.coarse.persistence() < 0.5
        assert cliff.learner.coarse.lasting_horizon() < 2.0


def _overlapping_rungs(config, steps=3000):
    """The ladder's learner after ``steps`` random steps with the rungs seen through
    overlapping bins, so that a neighbouring rung's pairs are near but do not predict; the
    reward is the rung's height."""
    agent = Agent(POSITIONS, 2, config=config, seed=0)
    centres = np.arange(POSITIONS)
    rung, reward = 3, 0.0
    for _ in range(steps):
        seen = np.clip(1.0 - np.abs(rung - centres) / 2.0, 0.0, 1.0)
        action = agent.step(seen, reward)
        if action.any():
            rung = int(np.clip(rung + (1 if action[0] else -1), 0, POSITIONS - 1))
        reward = rung / (POSITIONS - 1)
    return agent.learner


def _effect_over(learner, pairs):
    """Per slot, the count-weighted sum of the ``pairs``' reward effects and their count."""
    slot = learner.model.cause_action[pairs] + 1
    count = np.bincount(slot, weights=learner.model.count[pairs], minlength=3)
    effect_sum = np.bincount(
        slot, weights=learner.model.count[pairs] * learner.model.reward_effect[pairs], minlength=3
    )
    return effect_sum, count


def _pooled(pool_count):
    """Random steps, the pairs' effect alone (no conjunction model) pooled at similarity 0.4,
    with ``pool_count`` as ``Config.lookahead_pool_count``."""
    return Config(
        effect_lookahead=1.0,
        exploration=1.0,
        lookahead_similarity=0.4,
        lookahead_pool_count=pool_count,
        conjunction_effect=0.0,
    )


@pytest.mark.slow
@pytest.mark.parametrize("pool_count", [0.5, 3.0, 1000.0])
def test_a_pool_count_shrinks_the_predicting_pairs_mean_toward_the_pooled_one(pool_count):
    """With ``lookahead_pool_count`` k each action's effect is (its predicting pairs'
    count-weighted sum + k x the pooled mean) / (their count + k): the predicting pairs'
    mean where their count is large against k, the pooled mean where it is small."""
    config = _pooled(pool_count)
    learner = _overlapping_rungs(config)
    similarity = learner._context_to_pairs
    trust, lasting = learner.coarse.fit_figures()
    assert trust > 0.5
    pooled_sum, pooled_count = _effect_over(learner, np.flatnonzero(similarity >= 0.4))
    near_sum, near_count = _effect_over(
        learner, np.flatnonzero(similarity >= config.similarity_threshold)
    )
    pooled_mean = pooled_sum / np.maximum(pooled_count, 1.0)
    effect = (near_sum + pool_count * pooled_mean) / (near_count + pool_count)
    np.testing.assert_allclose(
        learner._lookahead, trust * (effect * lasting + learner.lookahead.one_time_reward)
    )
    moves = near_count[1:]  # the slots of climbing and descending, which the walk tried
    assert (moves > 0).all()
    near_mean = near_sum[1:] / moves
    between = np.abs(effect[1:] - near_mean) + np.abs(effect[1:] - pooled_mean[1:])
    np.testing.assert_allclose(between, np.abs(near_mean - pooled_mean[1:]))  # between the two
    if pool_count > 10 * moves.max():
        np.testing.assert_allclose(
            effect[1:], pooled_mean[1:], atol=0.1 * np.abs(pooled_mean[1:]).max()
        )
    if pool_count < 0.1 * moves.min():
        np.testing.assert_allclose(effect[1:], near_mean, atol=0.1 * np.abs(near_mean).max())


def test_a_lookahead_pool_count_out_of_range_is_refused():
    for bad in (0.0, -1.0, 2e6, float("nan"), True):
        with pytest.raises(ValueError, match="Config.lookahead_pool_count must be a number in"):
            Config(lookahead_pool_count=bad)


def test_a_lookahead_similarity_out_of_range_is_refused():
    for bad in (0.0, 1.5, float("nan"), None):
        with pytest.raises(ValueError, match="Config.lookahead_similarity must be a number in"):
            Config(lookahead_similarity=bad)
