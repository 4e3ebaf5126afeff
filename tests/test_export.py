"""becca export --minari: real logs of real runs written as Minari datasets and read back with minari."""

from __future__ import annotations

import json

import minari
import numpy as np
import pytest

import becca
import worlds
from testbed import logs
from testbed.cli import main


@pytest.fixture(autouse=True)
def datasets_dir(tmp_path, monkeypatch):
    # Minari writes and reads here only; nothing is downloaded.
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    return tmp_path / "datasets"


def record(name: str, steps: int, path, seed: int = 0, **options):
    world = worlds.make(name, **options)
    try:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=seed)
        becca.run(agent, world, steps, seed=seed, callbacks=[logs.Recorder(str(path))])
    finally:
        world.close()
    return path


@pytest.mark.slow
def test_mural_log_round_trips_through_minari(tmp_path, capsys):
    log_path = record("mural", 60, tmp_path / "mural.mcap")
    assert main(["export", str(log_path), "--minari", "becca/mural-v0"]) == 0
    assert "1 logs, 1 episodes, 60 steps" in capsys.readouterr().out
    dataset = minari.load_dataset("becca/mural-v0")
    log = logs.read(log_path)
    assert dataset.total_episodes == 1 and dataset.total_steps == 60
    (episode,) = list(dataset.iterate_episodes())
    f32 = np.float32
    np.testing.assert_array_equal(episode.observations[0], log.initial_observation.astype(f32))
    np.testing.assert_array_equal(episode.observations[1:], log.observations.astype(f32))
    np.testing.assert_array_equal(episode.actions, log.actions.astype(f32))
    np.testing.assert_array_equal(episode.rewards, log.rewards)
    assert episode.observations[1:].std() > 0.01  # rendered views, not zeros
    # The mural never ends: the run's end truncates its one episode.
    assert not episode.terminations.any() and episode.truncations.tolist() == [False] * 59 + [True]
    assert dataset.observation_space.shape == (50,) and dataset.action_space.shape == (8,)


@pytest.mark.slow
def test_recover_environment_gives_the_env_whose_spaces_hold_the_steps(tmp_path):
    record("mural", 40, tmp_path / "mural.mcap")
    assert main(["export", str(tmp_path / "mural.mcap"), "--minari", "becca/mural-v0"]) == 0
    dataset = minari.load_dataset("becca/mural-v0")
    env = dataset.recover_environment()
    try:
        assert env.spec.id == "becca/mural-v0"
        assert env.spec.kwargs["action_type"] == "box" and env.spec.kwargs["n_pixels"] == 5
        assert env.observation_space == dataset.observation_space
        assert env.action_space == dataset.action_space
        (episode,) = list(dataset.iterate_episodes())
        assert all(env.observation_space.contains(o) for o in episode.observations)
        assert all(env.action_space.contains(a) for a in episode.actions)
        observation, _ = env.reset(seed=0)
        assert observation.shape == (50,) and observation.std() > 0.01  # it renders the mural
        observation, reward, *_ = env.step(episode.actions[0])  # a logged action drives it
        assert env.observation_space.contains(observation) and -1 <= reward <= 1
    finally:
        env.close()
    metadata = dataset.storage.metadata
    assert metadata["becca_world"] == "mural"
    assert metadata["observation_encoding"].startswith("the observation vector of the BECCA world")
    assert json.loads(metadata["observation_names"])[:2] == ["pixel[0,0]", "pixel[0,1]"]


def test_gym_world_datasets_say_their_observations_are_beccas_encoding(tmp_path):
    log_path = record("gym:CartPole-v1", 50, tmp_path / "cartpole.mcap")
    assert main(["export", str(log_path), "--minari", "cartpole-v0"]) == 0
    dataset = minari.load_dataset("cartpole-v0")
    metadata = dataset.storage.metadata
    assert "BECCA's encoding of the Gymnasium env 'CartPole-v1'" in metadata["observation_encoding"]
    assert json.loads(metadata["becca_world_options"])["bins"] == 7
    env = dataset.recover_environment()
    try:
        # The recovered env is the world as BECCA saw it: 4 elements x 7 bins, not CartPole's 4 floats.
        assert env.observation_space.shape == (28,) == dataset.observation_space.shape
        assert env.action_space.shape == (2,)
        steps = np.concatenate([e.observations for e in dataset.iterate_episodes()])
        assert all(env.observation_space.contains(o) for o in steps)
        observation, _ = env.reset(seed=0)
        # One bin set per CartPole element, the same code as the logged steps.
        assert observation.shape == steps[0].shape
        np.testing.assert_allclose(
            observation.reshape(4, 7).sum(axis=1), steps[0].reshape(4, 7).sum(axis=1), rtol=1e-5
        )
    finally:
        env.close()


@pytest.mark.slow
def test_gym_episodes_become_minari_episodes_with_terminations(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    paths = [record("gym:CartPole-v1", 150, runs / f"cartpole{seed}.mcap", seed) for seed in (0, 1)]
    assert main(["export", str(runs), "--minari", "cartpole-v0"]) == 0
    dataset = minari.load_dataset("cartpole-v0")
    episodes = list(dataset.iterate_episodes())
    read = [logs.read(path) for path in paths]
    # Every fall the world counted ends an episode, plus the cut at each run's end.
    falls = [int(log.states["episodes"][-1]) for log in read]
    last_is_fall = [bool(np.diff(log.states["episodes"], prepend=0)[-1]) for log in read]
    assert len(episodes) == sum(f + (not last) for f, last in zip(falls, last_is_fall))
    assert dataset.total_steps == 300
    # Concatenated in order, the episodes are the logs again.
    np.testing.assert_array_equal(
        np.concatenate([e.actions for e in episodes]),
        np.concatenate([log.actions for log in read]),
    )
    np.testing.assert_array_equal(
        np.concatenate([e.rewards for e in episodes]),
        np.concatenate([log.rewards for log in read]),
    )
    for episode in episodes:
        assert episode.terminations.sum() + episode.truncations.sum() == 1
        assert episode.terminations[-1] or episode.truncations[-1]
        assert len(episode.observations) == len(episode.actions) + 1
        # CartPole's default mapping: a fall (termination) pays -1, a step alive 0.
        assert (episode.rewards[-1] == -1.0) == bool(episode.terminations[-1])
    assert sum(bool(e.terminations[-1]) for e in episodes) == sum(falls)


@pytest.mark.slow
def test_existing_dataset_and_mixed_worlds_are_refused(tmp_path, capsys):
    mural = record("grid_1D", 20, tmp_path / "grid.mcap")
    assert main(["export", str(mural), "--minari", "grid-v0"]) == 0
    assert main(["export", str(mural), "--minari", "grid-v0"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert minari.load_dataset("grid-v0").total_steps == 20  # left as it was
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    record("grid_1D", 10, mixed / "a.mcap")
    record("fruit", 10, mixed / "b.mcap")
    assert main(["export", str(mixed), "--minari", "mixed-v0"]) == 2
    assert "one world at a time" in capsys.readouterr().err
    options = tmp_path / "options"
    options.mkdir()
    record("grid_1D", 10, options / "a.mcap")
    record("grid_1D", 10, options / "b.mcap", energy_cost=0.05)
    assert main(["export", str(options), "--minari", "options-v0"]) == 2
    assert "world options" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "none.mcap"), "--minari", "x-v0"]) == 2
    assert "no such file" in capsys.readouterr().err
