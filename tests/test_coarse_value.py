"""The coarse-coded value (becca/coarse_value.py, Config.coarse_weight): hand-made streams whose
answer is known."""

import numpy as np
import pytest

from becca import Agent, Config
from becca.coarse_value import CoarseValue
from helpers import population


def test_a_value_learned_on_both_sides_of_a_state_carries_to_it():
    value = CoarseValue(10, 1, rate=0.5, discount=0.9)
    ones = np.ones(10)
    seen = [x for x in np.linspace(0, 1, 21) if abs(x - 0.5) > 0.12]  # nothing near 0.5
    for _ in range(200):
        for x in seen:
            value.update(value.code(population(x), ones), 0, target=x)
    for x in (0.45, 0.5, 0.55):  # never coded, between what was
        assert abs(value.values(value.code(population(x), ones))[0] - x) < 0.08


def test_the_products_of_two_inputs_fit_a_value_no_sum_of_inputs_can():
    """Two binary quantities, each coded one-hot; the value is 1 where they agree (an XOR)."""
    value = CoarseValue(4, 1, rate=0.5, discount=0.9)
    ones = np.ones(4)
    cases = [(a, b, float(a == b)) for a in (0, 1) for b in (0, 1)]
    code = lambda a, b: value.code(np.concatenate([np.eye(2)[a], np.eye(2)[b]]), ones)  # noqa: E731
    for _ in range(300):
        for a, b, target in cases:
            value.update(code(a, b), 0, target)
    for a, b, target in cases:
        assert abs(value.values(code(a, b))[0] - target) < 0.02
    assert value.theta.shape == (1, CoarseValue.size(4)) == (1, 4 + 6 + 1)


def test_irrelevant_inputs_are_left_out_of_the_code():
    value = CoarseValue(3, 2, rate=0.1, discount=0.9)
    phi = value.code(np.array([1.0, 1.0, 1.0]), np.array([1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(phi, [1, 0, 1, 0, 1, 0, 1])  # x, x0x1 x0x2 x1x2, 1


def test_optimism_is_the_best_reward_seen_over_one_minus_the_discount():
    value = CoarseValue(2, 3, rate=0.1, discount=0.9)
    phi = value.code(np.array([1.0, 0.0]), np.ones(2))
    value.see_reward(-1.0)  # no better than the 0 it starts from
    np.testing.assert_allclose(value.values(phi), 0.0)
    value.see_reward(0.5)
    np.testing.assert_allclose(value.values(phi), 5.0)
    value.see_reward(1.0)
    value.see_reward(0.2)
    np.testing.assert_allclose(value.values(phi), 10.0)


def _one_state(agent, steps, paying=0):
    """One context; action ``paying`` earns 1 and every other choice 0."""
    reward, rewards = 0.0, []
    for _ in range(steps):
        action = agent.step(np.array([1.0, 0.0, 1.0]), reward)
        reward = 1.0 if action.max() > 0 and int(action.argmax()) == paying else 0.0
        rewards.append(reward)
    return np.array(rewards)


@pytest.mark.slow
def test_the_optimism_bonus_fades_with_experience_and_is_not_learned():
    agent = Agent(3, 3, seed=0)
    rl = agent.learner
    assert rl.coarse is not None
    agent.step(np.array([1.0, 0.0, 1.0]), 0.0)
    np.testing.assert_allclose(rl._bonus, rl.config.unknown_value)  # nothing tried anywhere
    rewards = _one_state(agent, 1500)
    assert rewards[750:].mean() > 0.9
    # An action's bonus fades with its own experience near the context: the paying action
    # (slot 1) was taken about a thousand times, the others a few times each.
    assert rl._bonus[1] < 0.02
    assert (rl._bonus[[0, 2, 3]] <= rl.config.unknown_value / 2).all()
    # Values are learned from the estimates without the bonus: the return of 1 per step
    # is 1 / (1 - 0.9) = 10, and a bootstrapped bonus would push values past it.
    paying = rl.model.cause_action[: rl.n_pairs] == 0
    assert 9.0 < rl.model.value[: rl.n_pairs][paying].max() < 10.2


def test_a_coarse_value_agent_round_trips_through_a_file(tmp_path):
    agent = Agent(3, 3, seed=1)
    rng = np.random.default_rng(1)
    for x in rng.random((300, 3)):  # varied, so that inputs become relevant and are counted
        agent.step(x, float(x[0] > 0.5))
    _one_state(agent, 300, paying=2)
    agent.save(tmp_path / "a.npz")
    loaded = Agent.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(agent.learner.coarse.theta, loaded.learner.coarse.theta)
    np.testing.assert_array_equal(agent.learner._previous_phi, loaded.learner._previous_phi)
    assert agent.learner.coarse.trace.any()  # the default keeps traces, and they are saved
    np.testing.assert_array_equal(agent.learner.coarse.trace, loaded.learner.coarse.trace)
    assert agent.learner.coarse.visits.any()  # the pseudo-counts' sums are saved too
    np.testing.assert_array_equal(agent.learner.coarse.visits, loaded.learner.coarse.visits)
    np.testing.assert_array_equal(_one_state(agent, 200, 2), _one_state(loaded, 200, 2))


def test_without_the_coarse_value_the_learner_keeps_none():
    assert Agent(3, 3, seed=0, config=Config(coarse_weight=0.0)).learner.coarse is None
    assert not hasattr(Agent(3, 3, seed=0, config=Config.paper()).learner, "coarse")


def test_traces_carry_a_reward_back_along_the_contexts_that_led_to_it():
    """A chain of five one-hot contexts walked once, with a reward of 1 on reaching the last.
    Without traces only the last context before it learns; with lambda > 0 each earlier one
    learns (discount x lambda)^k of that, and the update matches TD(lambda)'s closed form."""
    chain = np.eye(5)
    for lam in (0.0, 0.7):
        value = CoarseValue(5, 1, rate=0.5, discount=0.9, trace=lam)
        codes = [value.code(x, np.ones(5)) for x in chain]
        for k in range(4):
            value.update(codes[k], 0, target=1.0 if k == 3 else 0.0)
        learned = np.array([value.values(phi)[0] for phi in codes[:4]])
        # Each code is its one-hot, no products and the constant, which all four share.
        own = learned - value.theta[0, -1]
        assert own[3] > 0.2
        expected = (0.9 * lam) ** np.arange(3, 0, -1) if lam else np.zeros(3)
        np.testing.assert_allclose(own[:3] / own[3], expected, atol=1e-12)


def test_flushing_the_decayed_traces_changes_no_value(monkeypatch):
    """The traces' tiny entries are zeroed (so they never reach the slow subnormal floats);
    the weights come out bit for bit as they would without it."""
    from becca import coarse_value

    rng = np.random.default_rng(0)
    codes = (rng.random((3000, 6)) < 0.3) * rng.random((3000, 6))
    codes[1000:, 3:] = 0.0  # three inputs fall silent: their traces decay for 2,000 steps
    runs = []
    for interval in (coarse_value.TRACE_FLUSH_INTERVAL, 10**9):
        monkeypatch.setattr(coarse_value, "TRACE_FLUSH_INTERVAL", interval)
        value = CoarseValue(6, 3, rate=0.3, discount=0.9, trace=0.7)
        for t, x in enumerate(codes):
            value.update(value.code(x, np.ones(6)), t % 3, target=float(x[0] > 0.5))
        runs.append((value.theta.copy(), value.trace.copy()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert (runs[0][1] == 0).sum() > (runs[1][1] == 0).sum()  # the flush did zero some
    assert np.abs(runs[1][1][runs[0][1] == 0]).max() < 1e-150  # and only what had decayed away


def test_a_pseudo_count_is_the_sum_of_cosines_with_the_codes_an_action_was_taken_at():
    """Slot 0 taken 3 times at one code and once at a neighbour's: its count at the code is
    3 + the neighbours' cosine; a code sharing nothing with them (the constant element is
    left out) counts 0, and slot 1, never taken, counts 0 everywhere."""
    value = CoarseValue(10, 2, rate=0.1, discount=0.9)
    ones = np.ones(10)
    here, near, far = (value.unit_code(value.code(population(x), ones)) for x in (0.3, 0.35, 0.9))
    assert here[-1] == 0.0 and abs(np.linalg.norm(here) - 1.0) < 1e-12
    for _ in range(3):
        value.visit(here, 0)
    value.visit(near, 0)
    cosine = float(here @ near)
    assert 0.1 < cosine < 0.9
    np.testing.assert_allclose(value.counts(here), [3.0 + cosine, 0.0])
    np.testing.assert_allclose(value.counts(far), [0.0, 0.0])
    nothing = value.unit_code(value.code(np.zeros(10), ones))
    np.testing.assert_array_equal(nothing, 0.0)  # nothing coded: no direction, no count


def _bonus_after_counted_experience(config, neighbours):
    """The bonus at the context 0.5 of an agent whose action 0 was counted (in the coarse code
    only, no pair made) once at each context of ``neighbours``."""
    agent = Agent(10, 2, seed=0, config=config)
    rl = agent.learner
    rl.context_weights[:10] = 1.0  # every input relevant (the relevance tests would take longer)
    agent.step(population(0.5), 0.0)
    for x in neighbours:
        unit = rl.coarse.unit_code(rl.coarse.code(population(x), rl.context_weights))
        rl.coarse.visit(unit, 1)  # slot 1: action 0
    agent.step(population(0.5), 0.0)
    return rl._bonus.copy()


def test_experience_near_a_context_fades_its_bonus():
    """An action taken many times at neighbouring contexts and never at this one: its bonus is
    small here, counted in the coarse code (no pair is near enough to count it), while an
    action never tried near here keeps its optimism."""
    u = Config().unknown_value
    wide = [x for x in np.linspace(0.3, 0.7, 41) if abs(x - 0.5) > 0.06]
    whole = _bonus_after_counted_experience(Config(), wide)
    assert whole[1] < u / 10
    assert whole[2] >= u / 2  # action 1, never tried near here, keeps its optimism


def test_the_reward_potential_is_the_worth_of_a_reward_the_inputs_predict():
    """A reward that is a function of one population-coded input is fit (R^2 near 1), and the
    potential is reward_potential x that reward / (1 - discount) at every context."""
    value = CoarseValue(10, 3, rate=0.1, discount=0.9, potential=0.5, potential_rate=0.2)
    ones = np.ones(10)
    rng = np.random.default_rng(3)
    for x in rng.random(5000):
        value.learn_reward(value.code(population(x), ones), x)
    assert value.reward_fit() > 0.98
    for x in (0.1, 0.5, 0.9):
        phi = value.code(population(x), ones)
        assert abs(value.potential_of(phi) - 0.5 * x / (1 - 0.9)) < 0.15
        np.testing.assert_allclose(value.values(phi), value.potential_of(phi))  # theta is 0


@pytest.mark.slow
def test_a_learned_persistence_values_a_departure_from_the_mean_for_as_long_as_it_lasts():
    """x drifts back to 0.5 by AR(1) with rho = 0.6 and the reward is x: r_hat fits x, its
    persistence is 0.6, and the potential is mu / (1 - discount) + (x - mu) / (1 - discount x
    rho) instead of x / (1 - discount)."""
    value = CoarseValue(
        10, 3, rate=0.1, discount=0.9, potential=1.0, potential_rate=0.2, persistence="learned"
    )
    ones = np.ones(10)
    rng = np.random.default_rng(6)
    x, phi = 0.5, None
    for _ in range(20_000):
        next_x = float(np.clip(0.5 + 0.6 * (x - 0.5) + rng.normal(0.0, 0.15), 0.0, 1.0))
        next_phi = value.code(population(next_x), ones)
        if phi is not None:
            value.learn_reward(phi, x)
            value.learn_persistence(phi, next_phi)
        x, phi = next_x, next_phi
    assert value.reward_fit() > 0.95
    assert value.persistence() == pytest.approx(0.6, abs=0.06)
    assert value.lasting_horizon() == pytest.approx(1 / (1 - 0.9 * value.persistence()))
    low, high = (value.potential_of(value.code(population(x), ones)) for x in (0.2, 0.8))
    assert high - low == pytest.approx(0.6 * value.reward_fit() / (1 - 0.9 * 0.6), rel=0.2)
    assert (low + high) / 2 == pytest.approx(0.5 * value.reward_fit() / (1 - 0.9), rel=0.1)


def test_an_unknown_persistence_is_refused():
    with pytest.raises(ValueError, match="persistence is 'forever', expected 'kept' or 'learned'"):
        CoarseValue(4, 2, rate=0.1, discount=0.9, persistence="forever")


def test_a_reward_the_inputs_do_not_predict_gives_no_potential():
    """A coin-flip reward, independent of the inputs, is not predictable: R^2 stays near 0 and
    the potential with it, so it adds nothing to any value."""
    value = CoarseValue(10, 3, rate=0.1, discount=0.9, potential=1.0)
    ones = np.ones(10)
    rng = np.random.default_rng(4)
    for x, flip in zip(rng.random(5000), rng.random(5000) < 0.5):
        value.learn_reward(value.code(population(x), ones), float(flip))
    assert value.reward_fit() < 0.05
    for x in (0.1, 0.5, 0.9):
        assert abs(value.potential_of(value.code(population(x), ones))) < 0.5


def test_with_a_potential_the_action_weights_learn_only_how_actions_differ():
    """Targets of reward / (1 - discount) plus an action's own offset: with the potential on,
    the potential carries the part the actions share and theta learns each action's offset."""
    value = CoarseValue(10, 2, rate=0.2, discount=0.9, potential=1.0, potential_rate=0.2)
    ones = np.ones(10)
    rng = np.random.default_rng(5)
    for x in rng.random(6000):
        phi = value.code(population(x), ones)
        value.learn_reward(phi, x)
        slot = int(rng.integers(2))
        value.update(phi, slot, target=x / (1 - 0.9) + (1.0 if slot else -1.0))
    for x in (0.2, 0.6):
        phi = value.code(population(x), ones)
        q = value.values(phi)
        assert abs(q[1] - q[0] - 2.0) < 0.3
        np.testing.assert_allclose(value.theta @ phi, [-1.0, 1.0], atol=0.5)


def test_a_reward_potential_agent_round_trips_through_a_file(tmp_path):
    agent = Agent(3, 3, config=Config(reward_potential=1.0), seed=2)
    rng = np.random.default_rng(2)
    for x in rng.random((400, 3)):
        agent.step(x, float(x[0]))
    coarse = agent.learner.coarse
    assert coarse.reward_weights.any() and coarse.reward_fit() > 0.0
    agent.save(tmp_path / "a.npz")
    loaded = Agent.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(coarse.reward_weights, loaded.learner.coarse.reward_weights)
    np.testing.assert_array_equal(coarse.reward_moments, loaded.learner.coarse.reward_moments)
    np.testing.assert_array_equal(_one_state(agent, 200, 2), _one_state(loaded, 200, 2))


def test_with_both_options_off_the_reward_potential_learns_nothing():
    agent = Agent(3, 3, config=Config(reward_potential=0.0, effect_lookahead=0.0), seed=2)
    rng = np.random.default_rng(2)
    for x in rng.random((300, 3)):
        agent.step(x, float(x[0]))
    assert not agent.learner.coarse.reward_weights.any()
    assert agent.learner.coarse.potential_of(agent.learner._phi) == 0.0


@pytest.mark.parametrize("bad", [-0.1, 1.5])
def test_a_reward_potential_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match=r"Config.reward_potential must be a number in"):
        Config(reward_potential=bad)


def _fitted(floor, noise, seed=7):
    """A coarse value whose r_hat is fitted to x plus Gaussian noise of std ``noise``."""
    value = CoarseValue(10, 3, rate=0.1, discount=0.9, potential=1.0, potential_rate=0.2,
                        fit_floor=floor)  # fmt: skip
    ones = np.ones(10)
    rng = np.random.default_rng(seed)
    for x in rng.random(6000):
        value.learn_reward(value.code(population(x), ones), x + rng.normal(0.0, noise))
    return value, ones


@pytest.mark.slow
def test_below_the_fit_floor_r_hat_is_not_trusted_and_the_potential_is_0():
    """x plus noise of twice its spread: r_hat explains about a fifth of the reward. With no
    floor the potential is weighted by that R^2; with a floor of 0.5 it is not trusted at
    all, and the potential is 0 at every context."""
    loose, ones = _fitted(0.0, 0.6)
    strict, _ = _fitted(0.5, 0.6)
    assert 0.1 < loose.reward_fit() < 0.35
    assert strict.reward_fit() == loose.reward_fit()  # the floor changes no fit
    assert loose.trust() == loose.reward_fit() and strict.trust() == 0.0
    for x in (0.1, 0.9):
        phi = loose.code(population(x), ones)
        assert loose.potential_of(phi) != 0.0 and strict.potential_of(phi) == 0.0


def test_above_the_fit_floor_the_trust_is_the_part_of_r2_above_it():
    value, ones = _fitted(0.3, 0.02)
    fit = value.reward_fit()
    assert fit > 0.95
    assert value.trust() == pytest.approx((fit - 0.3) / 0.7)
    phi = value.code(population(0.8), ones)
    r_hat = value.predicted_reward(phi)
    mean = value.persistence_moments[0]  # 0: persistence "kept", the worth is r_hat x horizon
    assert mean == 0.0
    assert value.potential_of(phi) == pytest.approx(value.trust() * r_hat / (1 - 0.9))


@pytest.mark.slow
def test_a_floor_over_every_r2_turns_both_options_off():
    """The potential and the lookahead are weighted by the trust in r_hat: under a floor that
    the fit never reaches, an agent with both options chooses what an agent without them does
    (and with no floor it does not)."""
    rng = np.random.default_rng(8)
    stream = rng.random((1500, 3))
    rewards = (np.roll(stream[:, 0], 1) > 0.5).astype(float)  # the last input 0 says it
    runs = {}
    for floor, potential, lookahead in ((0.95, 0.5, 1.0), (0.0, 0.0, 0.0), (0.0, 0.5, 1.0)):
        config = Config(reward_potential=potential, effect_lookahead=lookahead,
                        reward_fit_floor=floor)  # fmt: skip
        agent = Agent(3, 3, config=config, seed=4)
        actions = [agent.step(x, float(r)) for x, r in zip(stream, rewards)]
        runs[floor, potential] = agent, np.asarray(actions)
    floored, _ = runs[0.95, 0.5]
    assert 0.3 < floored.learner.coarse.reward_fit() < 0.95
    np.testing.assert_array_equal(runs[0.95, 0.5][1], runs[0.0, 0.0][1])
    assert (runs[0.0, 0.5][1] != runs[0.0, 0.0][1]).any()


@pytest.mark.parametrize("bad", [-0.1, 1.0, 1.5])
def test_a_fit_floor_out_of_range_is_refused(bad):
    with pytest.raises(ValueError, match=r"Config.reward_fit_floor must be a number in"):
        Config(reward_fit_floor=bad)
