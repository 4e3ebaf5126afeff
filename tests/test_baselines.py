"""Baseline agents: random, tabular Q-learning, expert, and make_agent."""

from __future__ import annotations

import numpy as np
import pytest

import becca
import worlds
from becca.baselines import ExpertAgent, QLearningAgent, RandomAgent, make_agent


class ContextualBandit(becca.World):
    """A tiny contextual bandit: a one-hot context of 3; reward 1 for the action matching it, else 0.

    The context is redrawn at random every step. It has no expert.
    """

    name = "bandit"
    n_observations = 3
    n_actions = 3

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.context = int(self.rng.integers(3))
        return np.eye(3)[self.context]

    def step(self, action):
        right = action.max() > 0.5 and int(np.argmax(action)) == self.context
        self.context = int(self.rng.integers(3))
        return np.eye(3)[self.context], 1.0 if right else 0.0


# RandomAgent ----------------------------------------------------------------------------------


def test_random_agent_issues_one_action_or_none_uniformly():
    agent = RandomAgent(4, seed=0)
    actions = np.array([agent.step(np.zeros(2), 0.0) for _ in range(5000)])
    assert set(np.unique(actions)) == {0.0, 1.0} and actions.sum(axis=1).max() == 1.0
    counts = np.bincount(np.where(actions.any(axis=1), actions.argmax(axis=1), 4), minlength=5)
    np.testing.assert_allclose(counts / 5000, 0.2, atol=0.03)


def test_agent_and_world_given_the_same_seed_draw_unrelated_streams():
    world = ContextualBandit()
    result = becca.run(RandomAgent(3, seed=0), world, 4000, seed=0)
    assert abs(result.mean_reward - 0.25) < 0.04  # 1 in 4 choices is right


def test_random_agent_is_deterministic_under_a_seed():
    def actions(seed):
        agent = RandomAgent(8, seed=seed)
        return np.array([agent.step(np.zeros(9), 0.0) for _ in range(100)])

    np.testing.assert_array_equal(actions(3), actions(3))
    assert not np.array_equal(actions(3), actions(4))


# QLearningAgent -------------------------------------------------------------------------------


def test_q_learning_state_key_bins_each_element():
    agent = QLearningAgent(4, 2, bins=4)
    assert agent.state_key(np.array([0.0, 0.26, 0.5, 1.0])) == (0, 1, 2, 3)
    assert QLearningAgent(3, 2, bins=2).state_key(np.array([0.49, 0.5, 1.0])) == (0, 1, 1)


def test_q_learning_update_credits_the_previous_state_and_choice():
    agent = QLearningAgent(2, 2, seed=0, epsilon=0.0, learning_rate=0.5, discount=0.9, bins=2)
    first = agent.step(np.array([1.0, 0.0]), 0.0)
    choice = int(first.argmax()) if first.any() else 2
    agent.step(np.array([0.0, 1.0]), 1.0)
    row = agent.q[(1, 0)]
    assert row[choice] == pytest.approx(0.5 * (1.0 + 0.9 * 0.0 - 0.0))
    assert np.count_nonzero(row) == 1


def test_q_learning_is_deterministic_under_a_seed():
    def run(seed):
        world = worlds.make("grid_1D")
        return becca.run(
            QLearningAgent(world.n_observations, world.n_actions, seed=seed), world, 500, seed=1
        )

    first, second, other = run(7), run(7), run(8)
    np.testing.assert_array_equal(first.actions, second.actions)
    np.testing.assert_array_equal(first.rewards, second.rewards)
    assert not np.array_equal(first.actions, other.actions)


@pytest.mark.slow
def test_q_learning_learns_a_contextual_bandit_better_than_random():
    random = becca.run(RandomAgent(3, seed=0), ContextualBandit(), 3000, seed=0)
    assert random.last_half_mean < 0.35  # 1 in 4 choices is right
    # Greedy 90% of the time and random 10%: 0.925 once learned. With the default
    # discount a context can first lock onto a wrong choice for a while, so give it time.
    learned = becca.run(QLearningAgent(3, 3, seed=0), ContextualBandit(), 6000, seed=0)
    assert learned.rewards[-1000:].mean() > 0.85
    myopic = becca.run(QLearningAgent(3, 3, seed=0, discount=0.0), ContextualBandit(), 2000, seed=0)
    assert myopic.last_half_mean > 0.85


@pytest.mark.parametrize(
    "options, option",
    [
        ({"bins": 1}, "bins"),
        ({"bins": 2.5}, "bins"),
        ({"learning_rate": 0.0}, "learning_rate"),
        ({"learning_rate": 1.5}, "learning_rate"),
        ({"discount": 1.0}, "discount"),
        ({"epsilon": -0.1}, "epsilon"),
    ],
)
def test_q_learning_rejects_bad_options(options, option):
    with pytest.raises(ValueError, match=f"QLearningAgent option '{option}'"):
        QLearningAgent(3, 2, **options)


def test_baselines_reject_bad_sizes_and_observations():
    with pytest.raises(ValueError, match="RandomAgent option 'n_actions'.*>= 1"):
        RandomAgent(0)
    with pytest.raises(ValueError, match="'n_observations'"):
        QLearningAgent(0, 2)
    agent = QLearningAgent(3, 2)
    with pytest.raises(
        ValueError, match="observation given to QLearningAgent: expected a vector of length 3"
    ):
        agent.step(np.zeros(4), 0.0)
    with pytest.raises(ValueError, match="reward given to QLearningAgent"):
        agent.step(np.zeros(3), 2.0)


# ExpertAgent and make_agent -------------------------------------------------------------------


def test_expert_agent_follows_the_world_expert():
    world = worlds.make("fruit")
    result = becca.run(ExpertAgent(world), world, 200, seed=0)
    assert result.mean_reward == 1.0


def test_make_agent_builds_each_kind_for_the_world():
    world = worlds.make("grid_2D_dc")
    becca_agent = make_agent("becca", world, seed=0, config=becca.Config())
    assert isinstance(becca_agent, becca.Agent)
    assert (becca_agent.n_observations, becca_agent.n_actions) == (10, 8)
    assert isinstance(make_agent("random", world, seed=0), RandomAgent)
    q = make_agent("qlearning", world, seed=0)
    assert isinstance(q, QLearningAgent) and (q.n_observations, q.n_actions, q.bins) == (10, 8, 4)
    expert = make_agent("expert", world)
    assert isinstance(expert, ExpertAgent) and expert.world is world
    for kind in ("random", "qlearning", "expert"):
        result = becca.run(make_agent(kind, world, seed=0), world, 20, seed=0)
        assert result.actions.shape == (20, 8)


def test_make_agent_errors_list_what_exists():
    world = worlds.make("grid_1D")
    with pytest.raises(
        ValueError,
        match="unknown agent kind 'ppo'; known kinds: becca, becca-paper, random, qlearning, expert",
    ):
        make_agent("ppo", world)
    with pytest.raises(
        ValueError,
        match="world 'bandit' has no expert; agent kinds available for it: becca, becca-paper, random, qlearning",
    ):
        make_agent("expert", ContextualBandit())
    with pytest.raises(ValueError, match="has no expert"):
        ExpertAgent(ContextualBandit())
