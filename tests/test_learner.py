"""Algorithm 2, step by step, on tiny hand-made inputs."""

import numpy as np
import pytest

from becca import Config
from becca.agent import make_learner
from becca.learner import IDLE

PAPER = Config.paper()


def learner(config=PAPER, n_features=4, n_actions=3, seed=0):
    rl = make_learner(n_features, n_actions, config, np.random.default_rng(seed))
    rl.width = n_features  # as if feature vectors of full length had been seen
    return rl


def test_attention_picks_the_most_active_feature_or_nothing():
    rl = learner()
    assert rl.attend(np.array([0.1, 0.7, 0.3, 0.0])) == 1
    assert rl.attend(np.zeros(4)) is None
    assert rl.attend(np.array([0.5, 0.0, 0.5, 0.0])) == 2, "ties go to the higher (newer) feature"


def test_working_memory_decays_and_adds_the_attended_feature():
    rl = learner(PAPER.replace(working_memory_decay=0.4))
    rl.update_working_memory(1, np.zeros(4))
    np.testing.assert_allclose(rl.working_memory, [0, 1, 0, 0])
    rl.update_working_memory(2, np.zeros(4))
    np.testing.assert_allclose(rl.working_memory, [0, 0.6, 1, 0])
    rl.update_working_memory(2, np.zeros(4))
    np.testing.assert_allclose(rl.working_memory, [0, 0.36, 1, 0])  # clipped at 1


def test_active_working_memory_adds_every_active_feature():
    rl = learner(Config(working_memory_decay=0.5))
    rl.update_working_memory(0, np.array([1.0, 0.0, 0.5, 0.0]))
    np.testing.assert_allclose(rl.working_memory, [1, 0, 0.5, 0])


@pytest.mark.parametrize("kind", ["paper", "general"])
def test_a_repeated_pair_increments_its_count_and_a_new_one_is_added(kind):
    rl = learner(PAPER if kind == "paper" else Config())
    if kind == "general":  # every input counts in the contexts
        rl.contexts.weights[:] = 1.0
        rl.contexts.refresh()
    wm = np.array([1.0, 0.0, 0.0, 0.0])
    model = rl.model
    first = rl.update_model(0, wm, effect=2)
    assert rl.n_pairs == 1 and model.count[first] == 1
    again = rl.update_model(0, wm * 0.99 + np.array([0, 0.01, 0, 0]), effect=2)  # similarity > 0.9
    assert again == first and model.count[first] == 2 and rl.n_pairs == 1
    other_effect = rl.update_model(0, wm, effect=3)
    other_action = rl.update_model(1, wm, effect=2)
    other_cause = rl.update_model(0, np.array([0.0, 1.0, 0.0, 0.0]), effect=2)
    assert len({first, other_effect, other_action, other_cause}) == 4 and rl.n_pairs == 4
    np.testing.assert_array_equal(model.count[:4], [2, 1, 1, 1])
    if kind == "paper":  # the stored cause is normalize(action + working memory)
        assert model.cause_action_weight[first] == pytest.approx(1 / np.sqrt(2))
        np.testing.assert_allclose(model.cause_working_memory[:, first], wm / np.sqrt(2), rtol=1e-6)
    else:  # the action is a key of its own, and the raw working memory is kept
        assert model.cause_action_weight[first] == 0.0
        np.testing.assert_allclose(model.cause_working_memory[:, first], wm, rtol=1e-6)


def test_with_a_large_working_memory_a_summed_cause_hardly_tells_actions_apart():
    """normalize(action + working memory) gives the action a weight of 1/sqrt(1 + |w|^2): with 9
    features active, two causes alike but for the action are 0.9 similar and merge into one pair
    (the paper's cause); the general learner keeps the action apart."""
    wm = np.r_[np.ones(9), np.zeros(3)]
    for config, merged in ((PAPER, True), (Config(), False)):
        rl = learner(config, n_features=12)
        first = rl.update_model(0, wm, effect=10)
        other_action = rl.update_model(1, wm, effect=10)
        assert (other_action == first) == merged
        assert rl.n_pairs == (1 if merged else 2)


def test_the_model_is_capped_and_replaces_its_least_counted_pair():
    rl = learner(PAPER.replace(max_pairs=2))
    wm = np.eye(4)
    rl.update_model(0, wm[0], 1)
    rl.update_model(0, wm[0], 1)
    rl.update_model(0, wm[1], 1)
    rl.update_model(0, wm[2], 1)  # full: replaces the pair counted once
    assert rl.n_pairs == 2
    np.testing.assert_array_equal(rl.model.count[:2], [2, 1])
    assert rl.model.cause_working_memory[2, 1] > 0


def test_paper_prediction_chooses_the_action_of_the_pair_with_highest_expected_reward():
    rl = learner()
    wm = np.array([1.0, 0.0, 0.0, 0.0])
    for _ in range(5):
        rl.update_model(0, wm, effect=1)  # action 0 in this context leads to feature 1
    rl.update_model(2, wm, effect=3)  # action 2 leads to feature 3
    rl.update_model(1, np.array([0.0, 0.0, 1.0, 0.0]), effect=3)  # another context
    rl.working_memory = wm.copy()
    rl.reward_map = np.array([0.0, -0.5, 0.0, 0.8])
    assert rl.select_by_pair() == 2
    rl.reward_map = np.array([0.0, 0.9, 0.0, 0.8])
    assert rl.select_by_pair() == 0


def _rare_rich_and_common_modest(config):
    """A context where action 0 led 5 times to feature 1 and action 2 once to feature 3."""
    rl = learner(config)
    wm = np.array([1.0, 0.0, 0.0, 0.0])
    for _ in range(5):
        rl.update_model(0, wm, effect=1)
    rl.update_model(2, wm, effect=3)
    rl.working_memory = wm.copy()
    rl.reward_map = np.array([0.0, 0.5, 0.0, 0.8])
    return rl


def test_expected_reward_per_action_normalizes_each_actions_prediction():
    # Each action's prediction is normalized on its own: action 2's expected reward is 0.8
    # against action 0's 0.5, though action 0's pairs weigh more (log(6) x 0.5 = 0.90 against
    # log(2) x 0.8 = 0.55 were the weights divided by one total).
    assert _rare_rich_and_common_modest(PAPER).select_by_pair() == 2


def test_expected_reward_per_action_breaks_ties_at_random():
    rl = _rare_rich_and_common_modest(PAPER)
    rl.reward_map[:] = 0.0  # nothing promises reward: actions 0 and 2 tie
    assert {rl.select_by_pair() for _ in range(40)} == {0, 2}


def test_value_planner_learns_the_value_of_each_action_in_context():
    rl = learner(Config(), n_features=2, n_actions=2)
    rl.working_memory = np.array([1.0, 0.0])
    assert (rl.predict_values() == Config().unknown_value).all()
    context = np.array([1.0, 0.0])
    for _ in range(20):
        good = rl.update_model(0, context, effect=0)
        rl.update_value(good, 1.0, 0.0)
        bad = rl.update_model(1, context, effect=0)
        rl.update_value(bad, -1.0, 0.0)
    values = rl.predict_values()  # by action index + 1: [idle, action 0, action 1]
    assert values[1] == pytest.approx(1.0) and values[2] == pytest.approx(-1.0)
    assert rl.greedy(values) == -1  # idling is untried here: optimism tries it first
    idle = rl.update_model(-1, context, effect=0)
    rl.update_value(idle, 0.0, 0.0)
    assert rl.greedy(rl.predict_values()) == 0


def test_exploration_replaces_a_fraction_alpha_of_actions():
    for config, kept in ((Config(exploration=0.3), 1 / 6), (PAPER.replace(exploration=0.3), 1 / 5)):
        rl = learner(config, n_actions=5)
        changed = sum(rl.explore(4) != 4 for _ in range(20000))
        # A random choice among 5 actions (and, general, idle) keeps action 4 one time in 5 (6).
        assert changed / 20000 == pytest.approx(0.3 * (1 - kept), abs=0.015)


def test_reward_map_moves_toward_reward_in_proportion_to_activity():
    rl = learner(PAPER.replace(reward_rate=0.1))
    rl.update_reward_map(np.array([1.0, 0.5, 0.0, 0.0]), 1.0)
    np.testing.assert_allclose(rl.reward_map, [0.1, 0.05, 0.0, 0.0])


def test_step_runs_the_whole_algorithm():
    rl = learner()
    actions = [rl.step(np.eye(4)[t % 4], 0.0) for t in range(50)]
    assert all(IDLE <= a < 3 for a in actions)
    assert rl.n_pairs > 0 and rl.attended == 49 % 4


@pytest.mark.slow
def test_value_target_bootstraps_from_the_chosen_action():
    """One context; action 0 earns 1 and every other slot (idle and actions 1, 2) earns 0, and
    every action is random (exploration 1). With discount 0.9, the targets of the action taken
    next (SARSA) learn the values of the random policy followed, whose worth is 0.25 / (1 - 0.9)
    = 2.5: Q(0) = 1 + 0.9 x 2.5 = 3.25 and 2.25 for the others (Q-learning's would be 10 and 9)."""
    config = Config(coarse_weight=0.0, exploration=1.0)  # the pairs' values alone
    rl = learner(config, n_features=2, n_actions=3, seed=4)
    reward, values = 0.0, []
    for t in range(6000):
        action = rl.step(np.array([1.0, 0.0]), reward)
        reward = 1.0 if action == 0 else 0.0
        if t >= 3000:
            values.append(rl.action_values.copy())  # slots: idle, action 0, 1, 2
    mean = np.mean(values, axis=0)
    assert mean[1] == pytest.approx(3.25, rel=0.1)
    np.testing.assert_allclose(mean[[0, 2, 3]], 2.25, rtol=0.1)


def test_the_coarse_value_bootstraps_from_the_best_estimate():
    """Each step the coarse value moves the last step's code toward reward + discount x the
    best estimate (without the optimism and the lookahead)."""
    rng = np.random.default_rng(2)
    config = Config()
    rl = learner(config, n_features=6, n_actions=3, seed=3)
    rl.set_primitive(6)  # all six inputs are observation elements: the coarse value codes them
    seen, update = [], rl.coarse.update
    rl.coarse.update = lambda phi, slot, target: (seen.append(target), update(phi, slot, target))
    reward = 0.0
    rl.step((rng.random(6) < 0.5).astype(float), reward)  # no last step to update yet
    for _t in range(399):
        features = (rng.random(6) < 0.5).astype(float)
        rl.step(features, reward)
        estimates = rl.action_values - rl._bonus - rl._lookahead
        assert seen[-1] == pytest.approx(reward + config.discount * estimates.max())
        reward = float(rng.uniform(-1, 1))
    assert len(seen) == 399


@pytest.mark.parametrize("action, following", [(1, 2.0), (2, 5.0)])
def test_a_pair_bootstraps_from_the_chosen_action_only_where_pairs_predict_it(action, following):
    rl = learner(Config(coarse_weight=0.0), n_features=2, n_actions=3)
    pair = rl.update_model(0, np.array([1.0, 0.0]), effect=0)
    rl.update_model(0, np.array([1.0, 0.0]), effect=0)  # counted twice: a running update
    rl.last_pair = pair
    rl.action_values = np.array([1.0, 5.0, 2.0, 0.0])  # idle, actions 0, 1, 2
    rl._pair_weight = np.array([0.0, 3.0, 2.0, 0.0])  # pairs predict for actions 0 and 1
    rl.update_values(0.5, action)  # action 1 is known: its own estimate; action 2 the best
    target = 0.5 + rl.config.discount * following
    assert rl.model.value[pair] == pytest.approx(rl.config.value_rate * target)
