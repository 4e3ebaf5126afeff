"""The lookahead's conjunction model (``Config.conjunction_effect``, :mod:`becca.conjunctions`)."""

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


def _conjoined_ladder(steps, weight=2.0, seed=0):
    config = Config(effect_lookahead=1.0, exploration=1.0, conjunction_effect=weight)
    agent = Agent(POSITIONS, 2, config=config, seed=seed)
    return agent, _climb(agent, steps)


def test_the_lookahead_adds_the_models_change_to_the_pairs_effect():
    agent, _ = _conjoined_ladder(3000)
    learner = agent.learner
    model = learner.conjunctions
    # On the ladder a climb raises r_hat and a descent lowers it, at every rung inside it.
    for rung in range(1, POSITIONS - 1):
        phi = learner.coarse.code(np.eye(POSITIONS)[rung], learner.context_weights)
        change = model.predict(model.code(phi))
        assert change[1] > 0.05 and change[2] < -0.05 and abs(change[0]) < 0.03
    # This step's lookahead: the predicting pairs' mean effect plus twice the model's.
    similarity = learner._context_to_pairs
    pairs = np.flatnonzero(similarity >= learner.config.similarity_threshold)
    slot = learner.cause_action[pairs] + 1
    count = np.bincount(slot, weights=learner.count[pairs], minlength=3)
    effect = np.bincount(
        slot, weights=learner.count[pairs] * learner.reward_effect[pairs], minlength=3
    ) / np.maximum(count, 1.0)
    effect += 2.0 * model.predict(model.code(learner._phi))
    trust, lasting = learner.coarse.fit_figures()
    assert trust > 0.5
    np.testing.assert_allclose(
        learner._lookahead, trust * (effect * lasting + learner.one_time_reward)
    )


def test_without_the_weight_there_is_no_model():
    agent, (actions, _, _) = _conjoined_ladder(400, weight=0.0)
    assert agent.learner.conjunctions is None
    plain = Agent(POSITIONS, 2, config=Config(effect_lookahead=1.0, exploration=1.0), seed=0)
    np.testing.assert_array_equal(_climb(plain, 400)[0], actions)


def test_the_conjunction_model_survives_a_save(tmp_path):
    config = Config(effect_lookahead=1.0, conjunction_effect=1.0)
    agent = Agent(POSITIONS, 2, config=config, seed=3)
    _, rung, reward = _climb(agent, 1500)
    assert agent.learner.conjunctions.theta.any()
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
