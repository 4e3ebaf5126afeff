"""Algorithm 2, step by step, on tiny hand-made inputs."""

import numpy as np
import pytest

from becca import Config
from becca.learner import IDLE, ReinforcementLearner

PAPER = Config.paper()


def learner(config=PAPER, n_features=4, n_actions=3, seed=0):
    rl = ReinforcementLearner(n_features, n_actions, config, np.random.default_rng(seed))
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


@pytest.mark.parametrize("cause_action", ["summed", "separate"])
def test_a_repeated_pair_increments_its_count_and_a_new_one_is_added(cause_action):
    rl = learner(Config(cause_action=cause_action, context="working_memory"))
    wm = np.array([1.0, 0.0, 0.0, 0.0])
    first = rl.update_model(0, wm, effect=2)
    assert rl.n_pairs == 1 and rl.count[first] == 1
    again = rl.update_model(0, wm * 0.99 + np.array([0, 0.01, 0, 0]), effect=2)  # similarity > 0.9
    assert again == first and rl.count[first] == 2 and rl.n_pairs == 1
    other_effect = rl.update_model(0, wm, effect=3)
    other_action = rl.update_model(1, wm, effect=2)
    other_cause = rl.update_model(0, np.array([0.0, 1.0, 0.0, 0.0]), effect=2)
    assert len({first, other_effect, other_action, other_cause}) == 4 and rl.n_pairs == 4
    np.testing.assert_array_equal(rl.count[:4], [2, 1, 1, 1])
    if cause_action == "summed":  # the stored cause is normalize(action + working memory)
        assert rl.cause_action_weight[first] == pytest.approx(1 / np.sqrt(2))
        np.testing.assert_allclose(rl.cause_working_memory[:, first], wm / np.sqrt(2), rtol=1e-6)
    else:  # the action is kept apart and the working memory normalized alone
        assert rl.cause_action_weight[first] == 0.0
        np.testing.assert_allclose(rl.cause_working_memory[:, first], wm, rtol=1e-6)


@pytest.mark.parametrize("cause_action, merged", [("summed", True), ("separate", False)])
def test_with_a_large_working_memory_a_summed_cause_hardly_tells_actions_apart(
    cause_action, merged
):
    """normalize(action + working memory) gives the action a weight of 1/sqrt(1 + |w|^2): with 9
    features active, two causes alike but for the action are 0.9 similar and merge into one pair."""
    rl = learner(Config(cause_action=cause_action, context="working_memory"), n_features=12)
    wm = np.r_[np.ones(9), np.zeros(3)]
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
    np.testing.assert_array_equal(rl.count[:2], [2, 1])
    assert rl.cause_working_memory[2, 1] > 0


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
    # per pair: log(6) x 0.5 = 0.90 for action 0 beats log(2) x 0.8 = 0.55 for action 2, since
    # the weights are divided by one total; per action each prediction is normalized on its own,
    # so action 2's expected reward is 0.8 against action 0's 0.5.
    assert (
        _rare_rich_and_common_modest(PAPER.replace(expected_reward="per_pair")).select_by_pair()
        == 0
    )
    assert (
        _rare_rich_and_common_modest(PAPER.replace(expected_reward="per_action")).select_by_pair()
        == 2
    )
    assert PAPER.expected_reward == "per_action" and Config().expected_reward == "per_pair"


def test_expected_reward_per_action_breaks_ties_at_random_and_per_pair_takes_the_first():
    choices = {}
    for reading in ("per_pair", "per_action"):
        rl = _rare_rich_and_common_modest(PAPER.replace(expected_reward=reading))
        rl.reward_map[:] = 0.0  # nothing promises reward: actions 0 and 2 tie
        choices[reading] = {rl.select_by_pair() for _ in range(40)}
    assert choices["per_pair"] == {0}
    assert choices["per_action"] == {0, 2}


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
    for idle, kept in ((True, 1 / 6), (False, 1 / 5)):
        rl = learner(PAPER.replace(exploration=0.3, idle_action=idle), n_actions=5)
        changed = sum(rl.explore(4) != 4 for _ in range(20000))
        # A random choice among 5 actions (and idle) keeps action 4 one time in 5 (6).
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


@pytest.mark.parametrize("cause_action", ["summed", "separate"])
def test_predictions_match_the_cosine_definition_on_sparse_and_dense_memories(cause_action):
    """The vectorized predictions equal the definition: a pair predicts for its action when
    cos(its cause, action + working memory) >= threshold ("summed"), or cos(its cause's
    working memory, working memory) >= threshold ("separate"); its action's value is the
    count-weighted mean of the predicting pairs' values."""
    rng = np.random.default_rng(5)
    rl = learner(
        Config(cause_action=cause_action, context="working_memory"), n_features=40, n_actions=3
    )
    contexts = (rng.random((6, 40)) < 0.15) * rng.random((6, 40))
    for _ in range(300):
        context = contexts[rng.integers(6)] * (rng.random(40) < 0.9)
        pair = rl.update_model(int(rng.integers(-1, 3)), context, effect=int(rng.integers(40)))
        rl.update_value(pair, float(rng.uniform(-1, 1)), 0.0)
    n = rl.n_pairs
    assert 10 < n < 300
    causes = np.column_stack([rl.cause_action_weight[:n], rl.cause_working_memory[:, :n].T])
    sparse = np.where(
        contexts[1] >= np.sort(contexts[1])[-2], contexts[1], 0.0
    )  # its two largest entries
    known = 0
    for w in (contexts[0], sparse, np.full(40, 0.5)):  # typical, sparse, dense
        rl.working_memory = w.copy()
        expected = np.full(4, Config().unknown_value)
        for action in range(-1, 3):
            acting = 0.0 if action == IDLE or cause_action == "separate" else 1.0
            query = np.concatenate([[acting], w])
            cosine = causes @ query / np.linalg.norm(query)
            predicting = (rl.cause_action[:n] == action) & (
                cosine >= Config().similarity_threshold - 1e-6
            )
            if predicting.any():
                expected[action + 1] = np.average(
                    rl.value[:n][predicting], weights=rl.count[:n][predicting]
                )
        np.testing.assert_allclose(rl.predict_values(), expected, rtol=1e-5)
        known += int((expected != Config().unknown_value).sum())
    assert known >= 2  # some predictions came from pairs, not only from optimism


@pytest.mark.parametrize(
    "value_target, worth",
    [("best", (10.0, 9.0)), ("chosen", (3.25, 2.25)), ("chosen_known", (3.25, 2.25))],
)
def test_value_target_bootstraps_from_the_best_or_the_chosen_action(value_target, worth):
    """One context; action 0 earns 1 and every other slot (idle and actions 1, 2) earns 0, and
    every action is random (exploration 1). With discount 0.9, Q-learning's targets learn the
    greedy values, Q(0) = 1 / (1 - 0.9) = 10 and 9 for the others; SARSA's learn those of the
    random policy followed, whose worth is 0.25 / (1 - 0.9) = 2.5: Q(0) = 1 + 0.9 x 2.5 = 3.25
    and 2.25 for the others. Once every action has its pair, "chosen_known" is "chosen"."""
    config = Config(
        context="working_memory", coarse_weight=0.0, exploration=1.0, value_target=value_target
    )  # the pairs' values alone
    rl = learner(config, n_features=2, n_actions=3, seed=4)
    reward, values = 0.0, []
    for t in range(6000):
        action = rl.step(np.array([1.0, 0.0]), reward)
        reward = 1.0 if action == 0 else 0.0
        if t >= 3000:
            values.append(rl.action_values.copy())  # slots: idle, action 0, 1, 2
    mean = np.mean(values, axis=0)
    assert mean[1] == pytest.approx(worth[0], rel=0.1)
    np.testing.assert_allclose(mean[[0, 2, 3]], worth[1], rtol=0.1)


@pytest.mark.parametrize("coarse_target", ["best", "chosen"])
def test_the_coarse_value_bootstraps_from_its_own_target(coarse_target):
    """Each step the coarse value moves the last step's code toward reward + discount x the
    best estimate ("best") or the estimate of the action now chosen ("chosen")."""
    rng = np.random.default_rng(2)
    config = Config(coarse_target=coarse_target, value_target="best")
    rl = learner(config, n_features=6, n_actions=3, seed=3)
    rl.set_primitive(6)  # all six inputs are observation elements: the coarse value codes them
    seen, update = [], rl.coarse.update
    rl.coarse.update = lambda phi, slot, target: (seen.append(target), update(phi, slot, target))
    reward = 0.0
    rl.step((rng.random(6) < 0.5).astype(float), reward)  # no last step to update yet
    for _t in range(399):
        features = (rng.random(6) < 0.5).astype(float)
        action = rl.step(features, reward)
        estimates = rl.action_values - rl._bonus
        following = estimates[action + 1] if coarse_target == "chosen" else estimates.max()
        assert seen[-1] == pytest.approx(reward + config.discount * following)
        reward = float(rng.uniform(-1, 1))
    assert len(seen) == 399


def test_chosen_known_bootstraps_from_the_chosen_action_only_where_pairs_predict_it():
    rl = learner(Config(value_target="chosen_known"), n_features=2, n_actions=3)
    estimates = np.array([1.0, 5.0, 2.0, 0.0])  # idle, actions 0, 1, 2
    rl._pair_weight = np.array([0.0, 3.0, 2.0, 0.0])  # pairs predict for actions 0 and 1
    assert rl.bootstrap_value(estimates, 1, "chosen_known") == 2.0  # known: its own estimate
    assert rl.bootstrap_value(estimates, 2, "chosen_known") == 5.0  # unknown: the best
    assert rl.bootstrap_value(estimates, 2, "chosen") == 0.0
    assert rl.bootstrap_value(estimates, 2, "best") == 5.0
