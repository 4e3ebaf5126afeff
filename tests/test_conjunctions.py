"""The lookahead's conjunction model (``Config.conjunction_effect``, ``conjunction_hold``,
``conjunction_baseline``, :mod:`becca.conjunctions`)."""

import itertools

import numpy as np
import pytest

from becca import Agent, Config
from becca.conjunctions import ACTIVE, BUCKETS, ConjunctionEffect
from tests.test_lookahead import POSITIONS, _climb


def test_the_code_holds_the_active_inputs_their_pairs_and_triples():
    x = np.zeros(20)
    x[[2, 5, 11, 17]] = [0.9, 0.5, 0.3, 0.7]
    x[8] = 0.01  # below the floor: left out
    index, values = ConjunctionEffect(20, 3).code(x)
    active = [0.9, 0.5, 0.3, 0.7]
    products = (
        active
        + [a * b for a, b in itertools.combinations(active, 2)]
        + [a * b * c for a, b, c in itertools.combinations(active, 3)]
    )
    assert index.size == values.size == 4 + 6 + 4
    np.testing.assert_allclose(np.sort(values), np.sort(products))
    assert index.min() >= 0 and index.max() < BUCKETS
    assert np.unique(index).size == index.size  # 14 conjunctions, no collision among them


def test_only_the_most_active_inputs_are_conjoined():
    x = np.linspace(0.1, 1.0, 30)
    index, values = ConjunctionEffect(30, 3).code(x)
    assert index.size == ACTIVE + ACTIVE * (ACTIVE - 1) // 2 + len(
        list(itertools.combinations(range(ACTIVE), 3))
    )
    assert values[:ACTIVE].min() == pytest.approx(x[-ACTIVE])  # the ACTIVE largest
    empty = ConjunctionEffect(30, 3).code(np.zeros(30))
    assert empty[0].size == 0
    model = ConjunctionEffect(30, 3)
    model.learn(empty, 1, 1.0)  # nothing to learn at an empty code
    assert not model.theta.any()


def test_a_change_that_needs_three_inputs_at_once_is_learned():
    """Slot 1 raises r_hat by 1 only where inputs 0, 1 and 2 are all on, slot 2 lowers it as
    much there; elsewhere neither changes it. No input or pair of inputs tells these contexts
    apart (each is on in half of them), their triple does."""
    rng = np.random.default_rng(0)
    model = ConjunctionEffect(12, 3)

    def context():
        x = (rng.random(12) < 0.5).astype(float)
        return x, float(x[:3].all())

    for _ in range(6000):
        x, conjoined = context()
        slot = int(rng.integers(3))
        model.learn(model.code(x), slot, conjoined * (0.0, 1.0, -1.0)[slot])
    on, off = [], []
    for _ in range(400):
        x, conjoined = context()
        (on if conjoined else off).append(model.predict(model.code(x)))
    on, off = np.array(on), np.array(off)
    assert on[:, 1].min() > 0.5 and on[:, 2].max() < -0.5
    assert np.abs(off[:, 1:]).max() < 0.35
    assert np.abs(np.concatenate([on[:, 0], off[:, 0]])).max() < 0.05


def _stuck_in_a_bandit(baseline):
    """Three contexts, each its one input on, drawn at random at every step whatever the slot;
    r_hat is 0 in context 0 and 1 in the others, so a step's change of r_hat is r_hat(next) -
    r_hat(here) whatever the action: 2/3 out of context 0 on average. In context 0 slot 1 is
    always taken (a wrong action an agent is stuck on), elsewhere any slot. Each slot's
    prediction in context 0, averaged over the last 3,000 of 6,000 steps."""
    rng = np.random.default_rng(0)
    model = ConjunctionEffect(3, 3, baseline=baseline)
    codes = [model.code(np.eye(3)[context]) for context in range(3)]
    r_hat = np.array([0.0, 1.0, 1.0])
    context, seen = 0, []
    for step in range(6000):
        slot = 1 if context == 0 else int(rng.integers(3))
        after = int(rng.integers(3))
        model.learn(codes[context], slot, r_hat[after] - r_hat[context])
        context = after
        if step >= 3000:
            seen.append(model.predict(codes[0]))
    return np.mean(seen, axis=0)


def test_a_baseline_keeps_what_follows_a_context_from_the_action_taken_there():
    """Without the baseline the rise of r_hat out of context 0 is learned as slot 1's, and the
    slots never taken there keep 0: slot 1 looks the best move. With it the rise is the
    baseline's, shared by every slot, and no slot stands out."""
    alone = _stuck_in_a_bandit(False)
    assert alone[1] == pytest.approx(2 / 3, abs=0.07) and alone[0] == alone[2] == 0.0
    shared = _stuck_in_a_bandit(True)
    np.testing.assert_allclose(shared, 2 / 3, atol=0.07)
    assert np.ptp(shared) < 0.03


def _hold_along_a_corridor(hold, baseline=False):
    """Six places in a row, each its one input on; slot 1 steps right, slot 2 left (walls at
    both ends). Stepping right lowers r_hat by 0.1 out of places 0, 1 and 2 and raises it by 1
    out of place 3: the one-step change says never to start, holding the step pays. The
    transitions come in random order, from both slots, as an agent's would. Slot 1's prediction
    at each place, averaged over the last 5,000 of 20,000 transitions (with the baseline it
    moves with the other slot's transitions too)."""
    rng = np.random.default_rng(1)
    model = ConjunctionEffect(6, 3, baseline=baseline)
    right = [-0.1, -0.1, -0.1, 1.0, 0.0, 0.0]
    codes = [model.code(np.eye(6)[place]) for place in range(6)]
    seen = []
    for step in range(20_000):
        place, slot = int(rng.integers(6)), int(rng.integers(1, 3))
        after = min(place + 1, 5) if slot == 1 else max(place - 1, 0)
        change = right[place] if slot == 1 else -right[after] if after != place else 0.0
        model.learn(codes[place], slot, change, codes[after], hold)
        if step >= 15_000:
            seen.append([model.predict(code)[1] for code in codes])
    return np.mean(seen, axis=0)


@pytest.mark.slow
def test_holding_a_move_that_pays_later_is_worth_starting():
    # G = change + hold x max(0, G after): from place 3, 1; from 2, -0.1 + 0.9 x 1 = 0.8; from
    # 1, 0.62; from 0, 0.458. Without the hold each place's one-step change.
    np.testing.assert_allclose(
        _hold_along_a_corridor(0.9), [0.458, 0.62, 0.8, 1.0, 0.0, 0.0], atol=0.02
    )
    np.testing.assert_allclose(
        _hold_along_a_corridor(0.0), [-0.1, -0.1, -0.1, 1.0, 0.0, 0.0], atol=0.02
    )
    # The baseline and the slot's own model together learn the same G, a little above it: the
    # baseline moves with the other slot's transitions, and max(0, .) lifts that noise.
    np.testing.assert_allclose(
        _hold_along_a_corridor(0.9, baseline=True), [0.458, 0.62, 0.8, 1.0, 0.0, 0.0], atol=0.035
    )


@pytest.mark.slow
def test_the_learner_learns_the_held_change_on_its_own_transitions():
    """On the ladder a climb raises r_hat at every rung: held, it is worth more than one step's
    change at the bottom, where the most rungs are left to climb."""
    climbs = []
    for hold in (0.0, 0.9):
        config = Config(effect_lookahead=1.0, exploration=1.0, conjunction_effect=1.0)
        agent = Agent(POSITIONS, 2, config=config.replace(conjunction_hold=hold), seed=0)
        _climb(agent, 3000)
        learner = agent.learner
        phi = learner.coarse.code(np.eye(POSITIONS)[1], learner.context_weights)
        climbs.append(learner.conjunctions.predict(learner.conjunctions.code(phi))[1])
    one_step, held = climbs
    assert one_step > 0.05 and held > 2.0 * one_step


def test_a_hold_out_of_range_is_refused():
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match="Config.conjunction_hold must be a number in"):
            Config(conjunction_hold=bad)


def _conjoined_ladder(steps, weight=2.0, seed=0):
    """The model of one step's change per action beside the predicting pairs' effect."""
    config = Config(
        effect_lookahead=1.0, exploration=1.0, conjunction_effect=weight, conjunction_hold=0.0
    )
    agent = Agent(POSITIONS, 2, config=config, seed=seed)
    return agent, _climb(agent, steps)


@pytest.mark.slow
def test_the_lookahead_adds_the_models_change_to_the_pairs_effect():
    agent, _ = _conjoined_ladder(3000)
    learner = agent.learner
    model = learner.conjunctions
    # On the ladder a climb raises r_hat and a descent lowers it, at every rung inside it.
    for rung in range(1, POSITIONS - 1):
        phi = learner.coarse.code(np.eye(POSITIONS)[rung], learner.context_weights)
        change = model.predict(model.code(phi))
        assert change[1] > 0.05 and change[2] < -0.05 and abs(change[0]) < 0.05
    # This step's lookahead: the predicting pairs' mean effect, with the pooled pairs' mean as its
    # prior, plus twice the model's (the code holds the whole context: coverage 1).
    c, pairs_model, similarity = learner.config, learner.model, learner._context_to_pairs

    def effect_over(pairs):
        slot = pairs_model.cause_action[pairs] + 1
        count = np.bincount(slot, weights=pairs_model.count[pairs], minlength=3)
        weighted = pairs_model.count[pairs] * pairs_model.reward_effect[pairs]
        return np.bincount(slot, weights=weighted, minlength=3), count

    near_sum, near_count = effect_over(np.flatnonzero(similarity >= c.similarity_threshold))
    pooled_sum, pooled_count = effect_over(np.flatnonzero(similarity >= c.lookahead_similarity))
    pooled = pooled_sum / np.maximum(pooled_count, 1.0)
    effect = (near_sum + c.lookahead_pool_count * pooled) / (near_count + c.lookahead_pool_count)
    assert model.coverage(learner._phi) == 1.0
    effect += 2.0 * model.predict(model.code(learner._phi))
    trust, lasting = learner.coarse.fit_figures()
    assert trust > 0.5
    np.testing.assert_allclose(
        learner._lookahead, trust * (effect * lasting + learner.lookahead.one_time_reward)
    )


def test_without_the_weight_there_is_no_model():
    agent, _ = _conjoined_ladder(400, weight=0.0)
    assert agent.learner.conjunctions is None and agent.learner.lookahead is not None
    assert agent.learner.model.reward_effect[: agent.n_pairs].any()  # the pairs' effects still


@pytest.mark.slow
@pytest.mark.parametrize("hold", [0.0, 0.9])
def test_the_conjunction_model_survives_a_save(tmp_path, hold):
    config = Config(effect_lookahead=1.0, conjunction_effect=1.0, conjunction_hold=hold)
    agent = Agent(POSITIONS, 2, config=config, seed=3)
    _, rung, reward = _climb(agent, 1500)
    theta = agent.learner.conjunctions.theta
    assert theta.any() and theta.shape[1] == 3 + 1  # the slots, and the baseline's column
    assert theta[:, -1].any()
    agent.save(tmp_path / "conjunctions.npz")
    loaded = Agent.load(tmp_path / "conjunctions.npz")
    np.testing.assert_array_equal(
        loaded.learner.conjunctions.theta, agent.learner.conjunctions.theta
    )
    np.testing.assert_array_equal(
        _climb(agent, 500, rung, reward)[0], _climb(loaded, 500, rung, reward)[0]
    )
    np.testing.assert_array_equal(
        loaded.learner.conjunctions.theta, agent.learner.conjunctions.theta
    )


def test_a_conjunction_weight_out_of_range_is_refused():
    for bad in (-0.5, 4.5, float("nan")):
        with pytest.raises(ValueError, match="Config.conjunction_effect must be a number in"):
            Config(conjunction_effect=bad)


def test_the_model_learns_nothing_while_the_predicted_reward_is_not_trusted():
    """Where the reward is noise that no input predicts, r_hat's fit stays under
    ``reward_fit_floor``: its changes are noise too, and the model is left untouched (nor is
    its code made), while on the ladder, where r_hat is trusted, it learns (above)."""
    rng = np.random.default_rng(4)
    config = Config(effect_lookahead=1.0, exploration=1.0, conjunction_effect=1.0)
    agent = Agent(10, 2, config=config, seed=4)
    reward = 0.0
    for _ in range(1500):
        agent.step((rng.random(10) < 0.5).astype(float), reward)
        reward = float(rng.uniform(-1.0, 1.0))
    learner = agent.learner
    assert learner.coarse.fit_figures()[0] == 0.0
    assert not learner.conjunctions.theta.any()
    assert learner.lookahead.code is None


def test_the_coverage_is_the_share_of_the_active_inputs_the_code_holds():
    model = ConjunctionEffect(40, 3)
    sparse = np.zeros(40)
    sparse[:ACTIVE] = np.linspace(0.1, 1.0, ACTIVE)
    assert model.coverage(sparse) == 1.0  # every active input is coded
    assert model.coverage(np.zeros(40)) == 1.0
    level = np.full(40, 0.5)
    level[30:] = 0.01  # below the floor: not active
    assert model.coverage(level) == pytest.approx(ACTIVE / 30)
    mixed = np.concatenate([np.full(ACTIVE, 0.9), np.full(28, 0.3)])
    assert model.coverage(mixed) == pytest.approx(ACTIVE * 0.9 / (ACTIVE * 0.9 + 28 * 0.3))
    # Inputs past ``n_inputs`` (the learner's features) are not the code's.
    assert model.coverage(np.concatenate([mixed, np.ones(5)])) == model.coverage(mixed)
