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


def test_climbing_pairs_raise_the_predicted_reward_and_moving_costs_once():
    # Random actions (exploration 1) visit every rung, so the known answer is learned everywhere.
    learner = _ladder(Config(effect_lookahead=1.0, exploration=1.0), 4000).learner
    assert learner.coarse.reward_fit() > 0.8
    n = learner.n_pairs
    effect, action = learner.reward_effect[:n], learner.cause_action[:n]
    climbs, descents, idles = effect[action == 0], effect[action == 1], effect[action == -1]
    assert climbs.size and descents.size and idles.size
    # A climb from below the top raises the height by 1/7, a descent lowers it, idling keeps it.
    assert np.median(climbs) == pytest.approx(1 / 7, abs=0.03)
    assert np.median(descents) == pytest.approx(-1 / 7, abs=0.03)
    assert np.abs(idles).max() < 1e-3
    # A move brings its cost beyond the predicted reward, idling nothing; r_hat's own level
    # (it averages the costs paid on arrival) shifts all three alike.
    assert learner.one_time_reward[0] - learner.one_time_reward[1:] == pytest.approx(
        [COST, COST], abs=0.05
    )


def test_off_by_default_nothing_is_learned_for_it():
    learner = _ladder(Config(), 1500).learner
    assert not learner.reward_effect[: learner.n_pairs].any()
    assert not learner.one_time_reward.any() and not learner._lookahead.any()
    assert not learner.coarse.reward_weights.any()  # no reward regression without a use


def test_the_lookahead_needs_the_coarse_value():
    with pytest.raises(ValueError, match="effect_lookahead is 1.0, which needs the coarse value"):
        Config(effect_lookahead=1.0, coarse_weight=0.0)
    with pytest.raises(ValueError, match="Config.effect_lookahead must be a number in"):
        Config(effect_lookahead=1.5)


def test_the_lookahead_survives_a_save(tmp_path):
    agent = Agent(POSITIONS, 2, config=Config(effect_lookahead=1.0), seed=3)
    _, rung, reward = _climb(agent, 1500)
    assert agent.learner.reward_effect[: agent.learner.n_pairs].any()
    agent.save(tmp_path / "lookahead.npz")
    loaded = Agent.load(tmp_path / "lookahead.npz")
    np.testing.assert_array_equal(loaded.learner.reward_effect, agent.learner.reward_effect)
    np.testing.assert_array_equal(loaded.learner.one_time_reward, agent.learner.one_time_reward)
    np.testing.assert_array_equal(
        _climb(agent, 500, rung, reward)[0], _climb(loaded, 500, rung, reward)[0]
    )
