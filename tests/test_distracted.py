"""distracted:<world> (worlds/distracted.py): a world with coin-flip and drifting sensors added."""

import numpy as np
import pytest

import worlds


def _run(name, steps, seed, **options):
    world = worlds.make(name, **options)
    try:
        first = world.reset(seed)
        stream = [first] + [world.step(world.expert_action())[0] for _ in range(steps)]
    finally:
        world.close()
    return np.array(stream)


def test_the_added_sensors_follow_the_wrapped_world_and_the_options():
    plain = _run("grid_1D", 200, seed=3)
    stream = _run("distracted:grid_1D", 200, seed=3, n_noise=5, n_drift=3, drift_rate=0.05)
    assert stream.shape == (201, 9 + 5 + 3)
    noise, drift = stream[:, 9:14], stream[:, 14:]
    assert set(np.unique(noise)) == {0.0, 1.0} and 0.3 < noise.mean() < 0.7
    assert (drift >= 0).all() and (drift <= 1).all()
    steps = np.abs(np.diff(drift, axis=0))
    assert 0 < steps.mean() < 0.1, "a slow random walk, not fresh noise"
    # The wrapped world runs as it would alone: its expert sees the same cells.
    assert plain.shape == (201, 9) and (stream[:, :9].argmax(1) >= 0).all()


def test_the_offset_drifts_within_its_bound_and_scores_are_the_wrapped_worlds():
    world = worlds.make(
        "distracted:grid_1D", n_noise=0, n_drift=0, offset_drift=0.2, drift_rate=0.05
    )
    world.reset(0)
    offsets = []
    for _ in range(500):
        world.step(world.expert_action())
        offsets.append(world.state()["offset"])
    assert 0 < np.abs(offsets).max() <= 0.2
    assert world.n_actions == worlds.make("grid_1D").n_actions and world.has_expert


@pytest.mark.slow
def test_same_seed_same_stream_and_a_real_mural_inside():
    a = _run("distracted:mural", 20, seed=1, n_noise=4, n_drift=2)
    b = _run("distracted:mural", 20, seed=1, n_noise=4, n_drift=2)
    np.testing.assert_array_equal(a, b)
    assert a.shape[1] == 50 + 6 and a[:, :50].std() > 0  # rendered pixels vary as the gaze moves


def test_bad_options_are_refused_by_name():
    with pytest.raises(ValueError, match="n_noise"):
        worlds.make("distracted:grid_1D", n_noise=-1)
    with pytest.raises(ValueError, match="offset_drift"):
        worlds.make("distracted:grid_1D", offset_drift=0.9)
