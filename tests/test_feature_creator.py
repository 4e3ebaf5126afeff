"""Algorithm 1, step by step, on tiny hand-made input streams."""

import numpy as np
import pytest

from becca import Config
from becca.feature_creator import FeatureCreator

FAST = Config(correlation_rate=0.02)


def correlated_stream(rng, steps, n_independent=1):
    """Inputs 0-2 are one coin flip copied three times; the rest are independent coin flips."""
    shared = rng.integers(0, 2, size=(steps, 1)).astype(float)
    independent = rng.integers(0, 2, size=(steps, n_independent)).astype(float)
    return np.hstack([shared, shared, shared, independent])


def test_input_is_sensed_followed_by_previous_modified_activity():
    fc = FeatureCreator(4, FAST)
    stream = correlated_stream(np.random.default_rng(0), 200)
    for x in stream:
        fc.step(x)
    previous = fc.modified_activity.copy()
    x = fc.form_input(stream[0])
    np.testing.assert_array_equal(x, np.concatenate([stream[0], previous]))


def test_correlation_estimate_is_pearson_of_the_stream():
    rng = np.random.default_rng(1)
    fc = FeatureCreator(3, Config(correlation_rate=0.002))
    a = rng.integers(0, 2, 20000).astype(float)
    b = np.where(rng.random(20000) < 0.8, a, 1 - a)  # agrees with a 80% of the time: Pearson 0.6
    c = rng.integers(0, 2, 20000).astype(float)
    for x in np.stack([a, b, c], axis=1):
        fc.update_correlation(x)
        fc.steps += 1
    corr = fc.correlation(np.arange(3))
    assert corr[0, 1] == pytest.approx(0.6, abs=0.1)
    assert abs(corr[0, 2]) < 0.1 and abs(corr[1, 2]) < 0.1
    assert corr[0, 0] == 0.0


@pytest.mark.slow
def test_correlated_inputs_nucleate_a_group_and_an_independent_input_never_joins():
    fc = FeatureCreator(4, Config(correlation_rate=0.02))
    stream = correlated_stream(np.random.default_rng(2), 3000)
    warmup = int(2 / 0.02)
    for t, x in enumerate(stream):
        fc.step(x)
        if t < warmup - 2:
            assert fc.n_groups == 0, "no group before the correlation estimate has warmed up"
    assert fc.n_groups >= 1
    np.testing.assert_array_equal(fc.groups[0], [0, 1, 2])
    assert all(3 not in g for g in fc.groups), "the independent input joined a group"


def test_novel_pattern_makes_a_feature_and_a_repeated_one_does_not():
    fc = FeatureCreator(4, FAST)
    for x in correlated_stream(np.random.default_rng(3), 300):
        fc.step(x)
    assert fc.n_groups == 1 and fc.n_features == 1  # the only pattern so far: (1, 1, 1)
    np.testing.assert_allclose(fc.feature_vectors()[0, :3], np.ones(3) / np.sqrt(3), rtol=1e-6)
    fc.step(np.array([1.0, 0.0, 0.0, 0.0]))  # cosine distance 1 - 1/sqrt(3) = 0.42 > 0.3
    assert fc.n_features == 2
    np.testing.assert_allclose(fc.feature_vectors()[1, :3], [1.0, 0.0, 0.0])
    fc.step(np.array([1.0, 0.0, 0.0, 1.0]))  # the same pattern inside the group
    fc.step(np.array([0.9, 0.1, 0.0, 0.0]))  # close to it: distance 0.006
    assert fc.n_features == 2
    fc.step(np.array([0.0, 0.0, 0.05, 0.0]))  # novel direction but fainter than min_feature_size
    assert fc.n_features == 2


def test_features_never_change_once_made():
    fc = FeatureCreator(4, FAST)
    stream = correlated_stream(np.random.default_rng(4), 400)
    for x in stream[:200]:
        fc.step(x)
    before = fc.feature_vectors().copy()
    for x in stream[200:]:
        fc.step(x)
    np.testing.assert_array_equal(
        fc.feature_vectors()[: before.shape[0], : before.shape[1]], before
    )


def test_winner_take_all_leaves_one_winner_per_group():
    fc = FeatureCreator(4, FAST)
    for x in correlated_stream(np.random.default_rng(5), 300):
        fc.step(x)
    fc.step(np.array([1.0, 0.0, 0.0, 0.0]))
    fc.step(np.array([0.0, 1.0, 0.0, 0.0]))
    assert fc.n_features == 3
    modified = fc.step(np.array([1.0, 1.0, 0.9, 0.0]))
    activity = fc.activity
    assert (activity > 0).sum() == 3, "all three features respond to this input"
    assert (modified > 0).sum() == 1
    assert modified[np.argmax(activity)] == activity.max()


def test_winner_take_all_keeps_the_most_active_feature_of_each_group_and_the_lowest_on_ties():
    """The winners equal the definition (sort by group, then activity descending, then index)
    on many features in groups of mixed sizes, with ties and groups all at 0."""
    rng = np.random.default_rng(8)
    fc = FeatureCreator(4, FAST)
    nf = 60
    fc.feature_group[:nf] = rng.integers(0, 12, nf)
    fc.n_features = nf
    for _ in range(20):
        activity = rng.choice([0.0, 0.25, 0.5, 0.75], nf)  # few levels: many ties
        activity[fc.feature_group[:nf] == 3] = 0.0
        groups = fc.feature_group[:nf]
        order = np.lexsort((np.arange(nf), -activity, groups))
        first = np.r_[True, groups[order[1:]] != groups[order[:-1]]]
        expected = np.zeros(nf)
        expected[order[first]] = activity[order[first]]
        np.testing.assert_array_equal(fc.winner_take_all(activity), expected)


def test_the_correlation_estimate_stops_once_no_group_can_nucleate():
    """With max_groups groups formed, step 2 is no longer taken: the estimate is never read
    again. Until then it moves every step."""
    fc = FeatureCreator(4, FAST.replace(max_groups=1))
    stream = correlated_stream(np.random.default_rng(9), 400, n_independent=1)
    for x in stream[:300]:
        scale, pending = fc.scale, fc.n_pending
        fc.step(x)
        if fc.n_groups == 0:
            assert (fc.scale, fc.n_pending) != (scale, pending)
    assert fc.n_groups == 1 and not fc.may_group()
    frozen = fc.state_arrays()
    for x in stream[300:]:
        fc.step(x)
    after = fc.state_arrays()
    for name in ("coactivity", "mean", "scale", "pending", "pending_weight"):
        np.testing.assert_array_equal(after[name], frozen[name], err_msg=name)
    assert after["steps"] == frozen["steps"] + 100


def test_feature_activity_is_the_cosine_of_feature_and_input():
    """The paper's feature . input divided by the group input's norm: 1 for a feature that the
    input matches, however strong (the dot product here would be sqrt(3))."""
    x = np.array([1.0, 1.0, 1.0, 0.0])
    fc = FeatureCreator(4, FAST)
    for s in correlated_stream(np.random.default_rng(6), 300):
        fc.step(s)
    fc.step(x)
    assert fc.activity[0] == pytest.approx(1.0, rel=1e-5)


def test_higher_level_feature_forms_from_coactive_lower_features():
    """Two groups form from two independent pairs; when the pairs start moving together,
    their features (fed back as inputs) correlate and make a group of their own."""
    rng = np.random.default_rng(7)
    config = Config(correlation_rate=0.02, nucleation_threshold=0.8, growth_threshold=0.8)
    fc = FeatureCreator(4, config)
    for _ in range(1500):  # a and b independent
        a, b = rng.integers(0, 2, 2)
        fc.step(np.array([a, a, b, b], dtype=float))
    assert [list(g) for g in fc.groups] == [[0, 1], [2, 3]] or [list(g) for g in fc.groups] == [
        [2, 3],
        [0, 1],
    ]
    assert fc.n_features == 2
    for _ in range(1500):  # now a and b are one signal
        a = rng.integers(0, 2)
        fc.step(np.array([a, a, a, a], dtype=float))
    assert fc.n_groups == 3
    top = fc.groups[2]
    assert set(top) == {4, 5}, "the third group is made of the two features"
    assert fc.feature_level().max() == 2
    footprint = fc.feature_footprints()[fc.feature_level() == 2][0]
    assert (footprint > 0).all(), "the higher-level feature responds to all four sensed inputs"


def test_caps_bound_groups_and_features():
    config = Config(
        correlation_rate=0.05,
        max_groups=2,
        max_features=3,
        nucleation_threshold=0.1,
        growth_threshold=0.05,
    )
    fc = FeatureCreator(12, config)
    rng = np.random.default_rng(8)
    base = rng.random((2000, 3))
    for x in np.repeat(base, 4, axis=1) * rng.random((2000, 12)):
        fc.step(x)
    assert fc.n_groups <= 2 and fc.n_features <= 3


def test_paper_preset_grows_a_group_by_an_input_whose_mean_correlation_is_above_0_1():
    # Inputs 0 and 1 correlate 0.9; input 2 correlates 0.15 with each. The paper preset's
    # threshold2 (0.1, docs/paper.md) takes input 2 into the group; the reading it replaced
    # (0.2) leaves it out.
    fixed = np.array([[0.0, 0.9, 0.15], [0.9, 0.0, 0.15], [0.15, 0.15, 0.0]])
    members = {}
    for threshold2 in (Config.paper().growth_threshold, 0.2):
        fc = FeatureCreator(3, Config.paper().replace(growth_threshold=threshold2))
        fc.steps = 10_000  # past the warm-up
        fc.correlation = lambda inputs: fixed[np.ix_(inputs, inputs)]
        members[threshold2] = fc.nucleate_group().tolist()
    assert Config.paper().growth_threshold == 0.1
    assert members == {0.1: [0, 1, 2], 0.2: [0, 1]}


def test_projection_reads_the_features_of_this_step_after_a_new_feature_and_a_load():
    """The projection keeps a contiguous copy of the feature matrix; it must follow a feature
    made this step and features replaced by a load of the same shape."""
    fc = FeatureCreator(4, FAST)
    for x in correlated_stream(np.random.default_rng(3), 300):
        fc.step(x)
    x = fc.form_input(np.array([1.0, 1.0, 1.0, 0.0]))
    group_norm = fc.group_input_norms(x)
    projection, _ = fc.feature_projection(x, group_norm)
    np.testing.assert_allclose(projection, fc.feature_vectors()[:, : x.size] @ x, rtol=1e-6)
    made = fc.step(np.array([1.0, 0.0, 0.0, 0.0]))  # a new feature, projected the same step
    assert fc.n_features == 2 and made[1] > 0
    state = fc.state_arrays()
    state["features"] = state["features"][::-1].copy()  # the same shape, other rows
    state["feature_group"] = state["feature_group"][::-1].copy()
    x = fc.form_input(np.array([1.0, 0.0, 0.0, 0.0]))
    fc.feature_projection(x, fc.group_input_norms(x))  # the copy is made for this shape
    fc.load_arrays(state)
    projection, _ = fc.feature_projection(x, fc.group_input_norms(x))
    np.testing.assert_allclose(projection, state["features"][:, : x.size] @ x, rtol=1e-6)
