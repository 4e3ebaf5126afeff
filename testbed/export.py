"""Export BECCA logs to Minari, Farama's format for offline reinforcement-learning datasets.

``becca export LOG.mcap --minari NAME`` (or a directory of logs) calls
:func:`export_minari`, which writes the dataset ``NAME`` under Minari's datasets
directory (``MINARI_DATASETS_PATH``, default ``~/.minari/datasets``), readable with
``minari.load_dataset(NAME)``. Nothing is downloaded or uploaded.

Each log (one run, :mod:`testbed.logs`) becomes one or more Minari episodes:

- ``observations`` (steps + 1, n_observations): the observation ``world.reset``
  returned, then the one returned after each step, as logged, in [0, 1];
- ``actions`` (steps, n_actions): the agent's action vectors, in [0, 1];
- ``rewards`` (steps,): the rewards, in [-1, 1];
- episode boundaries where the world has them: a world whose ``state()`` counts
  ``episodes`` (the ``gym:`` and ``dmc:`` worlds) ends one at each step that counts
  one more. The step is a termination when the state says ``terminated`` (the
  Gymnasium env terminated) and a truncation otherwise (a time limit). These worlds
  reset inside that step, so the episode's last observation is the one the world
  returned, which is already the next episode's first. The end of the run truncates
  the last episode; a world without episodes (mural, reach, ...) gives one episode per
  run.

The dataset names the environment its steps hold (``env_spec``): the world as a
Gymnasium env, ``becca/<world>-v0`` made by :class:`worlds.gym_adapter.BeccaEnv` with the
log's world options and ``action_type="box"``, so ``dataset.recover_environment()`` makes
it, and its spaces are the dataset's: observations ``Box(0, 1, (n_observations,),
float32)``, actions ``Box(0, 1, (n_actions,), float32)`` (the world's action vector;
graded values are half commands). The dataset's metadata says what the vectors are
(:func:`encodings`): ``observation_encoding`` (for ``gym:`` and ``dmc:`` worlds BECCA's
population-code encoding of the env's observation, not the env's own observation),
``action_encoding``, ``becca_world``, ``becca_world_options`` (JSON) and
``observation_names`` (JSON); the description names the world and the logs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from testbed.logs import Episode, no_steps_error, read

__all__ = ["encodings", "env_spec", "export_minari", "log_episodes", "log_paths"]


def log_paths(source: str | Path) -> list[Path]:
    """The logs of ``source``: the file itself, or a directory's ``*.mcap`` files, sorted."""
    source = Path(source)
    if source.is_dir():
        paths = sorted(source.glob("*.mcap"))
        if not paths:
            raise ValueError(f"{str(source)!r}: a directory with no .mcap logs in it")
        return paths
    if not source.is_file():
        raise ValueError(
            f"{str(source)!r}: no such file or directory (expected a BECCA log or a directory of them)"
        )
    return [source]


def log_episodes(log: Episode) -> list[dict[str, Any]]:
    """One log's steps cut into episodes (see the module docstring): dicts of numpy arrays."""
    steps = len(log)
    if steps == 0:
        return []
    observations = np.vstack([log.initial_observation[None, :], log.observations])
    counts = log.states.get("episodes")
    terminated = log.states.get("terminated")
    # Steps that ended an episode: the world counted one more there.
    boundaries = (
        []
        if counts is None
        else np.flatnonzero(np.diff(np.asarray(counts, dtype=np.int64), prepend=0) > 0).tolist()
    )
    ends = boundaries if boundaries and boundaries[-1] == steps - 1 else [*boundaries, steps - 1]
    episodes, start = [], 0
    for end in ends:
        terminal = end in boundaries and terminated is not None and bool(terminated[end])
        n = end - start + 1
        episodes.append(
            {
                "observations": observations[start : end + 2].astype(np.float32),
                "actions": log.actions[start : end + 1].astype(np.float32),
                "rewards": log.rewards[start : end + 1],
                "terminations": np.arange(n) == n - 1 if terminal else np.zeros(n, dtype=bool),
                "truncations": np.zeros(n, dtype=bool) if terminal else np.arange(n) == n - 1,
            }
        )
        start = end + 1
    return episodes


def env_spec(log: Episode):
    """The Gymnasium spec of the env whose steps ``log`` holds: ``becca/<world>-v0`` with box actions.

    Its kwargs are the log's world options, so ``gymnasium.make(spec)`` (Minari's
    ``recover_environment()``) makes the world as it was recorded. Prefix worlds
    (``gym:CartPole-v1``) are not registered with Gymnasium; the spec names its entry point.
    """
    from gymnasium.envs.registration import EnvSpec

    from worlds.gym_adapter import MAX_EPISODE_STEPS, env_id

    options = dict(log.metadata.get("world_options") or {})
    return EnvSpec(
        id=env_id(log.world),
        entry_point="worlds.gym_adapter:BeccaEnv",
        kwargs={"world": log.world, "action_type": "box", **options},
        max_episode_steps=MAX_EPISODE_STEPS,
    )


def encodings(log: Episode) -> dict[str, str]:
    """What a dataset's vectors are, for its metadata: observation and action encodings, world, names."""
    world = log.world
    prefix = world.split(":", 1)[0] if ":" in world else None
    if prefix in ("gym", "dmc"):
        source = "Gymnasium env" if prefix == "gym" else "dm_control task"
        observation = (
            f"BECCA's encoding of the {source} {world.split(':', 1)[1]!r}: each element of its "
            "observation as population-code bins in [0, 1] (or a Discrete state one-hot), as "
            f"worlds.make({world!r}) gives it; not the env's own observation"
        )
    else:
        observation = f"the observation vector of the BECCA world {world!r}, in [0, 1]"
    names = log.metadata.get("observation_names")
    return {
        "observation_encoding": observation
        + f", as gymnasium.make of the dataset's env_spec ({env_spec(log).id}) gives it",
        "action_encoding": (
            f"the world's action vector in [0, 1]^{log.actions.shape[1]} (1 issues a command, "
            "0.5 half of it), as the env_spec's BeccaEnv with action_type='box' takes it"
        ),
        "becca_world": world,
        "becca_world_options": json.dumps(log.metadata.get("world_options") or {}, sort_keys=True),
        "observation_names": json.dumps(names if names is not None else []),
    }


def export_minari(source: str | Path, name: str, *, author: str | None = None) -> dict[str, Any]:
    """Write the logs of ``source`` (a log or a directory of logs) as the Minari dataset ``name``.

    All logs must come from one world (same name and sizes). Raises ``ValueError``
    when a log is not a BECCA log, the logs disagree, or a dataset ``name`` already
    exists (it is left as it is). Returns a summary: dataset id, where it is, logs,
    episodes and steps.
    """
    import minari
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from minari.storage.datasets_root_dir import get_dataset_path

    paths = log_paths(source)
    logs = [read(path) for path in paths]
    for path, log in zip(paths, logs):
        if not len(log):
            raise no_steps_error(path)
    first = logs[0]
    shape = (first.world, first.observations.shape[1], first.actions.shape[1])
    for path, log in zip(paths, logs):
        if (log.world, log.observations.shape[1], log.actions.shape[1]) != shape:
            raise ValueError(
                f"{str(path)!r}: world {log.world!r} with {log.observations.shape[1]} observations and "
                f"{log.actions.shape[1]} actions, unlike {str(paths[0])!r} ({shape[0]!r}, {shape[1]}, {shape[2]}); "
                "export the logs of one world at a time"
            )
    if name in minari.list_local_datasets():
        raise ValueError(
            f"Minari dataset {name!r} already exists in {str(get_dataset_path(name))!r}; "
            "choose another name or delete it with `minari delete`"
        )
    buffers = []
    for log in logs:
        for episode in log_episodes(log):
            buffers.append(EpisodeBuffer(id=len(buffers), **episode))
    if not buffers:
        raise ValueError(f"{str(source)!r}: the logs hold no steps to export")
    options = [json.dumps(log.metadata.get("world_options") or {}, sort_keys=True) for log in logs]
    for path, text in zip(paths, options):
        if text != options[0]:
            raise ValueError(
                f"{str(path)!r}: world options {text} unlike {str(paths[0])!r}'s {options[0]}; "
                "export the logs of one world at a time"
            )
    spec = env_spec(first)
    dataset = minari.create_dataset_from_buffers(
        dataset_id=name,
        buffer=buffers,
        env=spec,
        algorithm_name="BECCA testbed log",
        author=author,
        description=(
            f"BECCA testbed logs of world {first.world!r} (as the env {spec.id}): "
            + ", ".join(path.name for path in paths)
        ),
        data_format="hdf5",
        requirements=["becca-testbed[worlds]"],
    )
    dataset.storage.update_metadata(encodings(first))
    return {
        "dataset_id": name,
        "path": str(get_dataset_path(name)),
        "logs": len(paths),
        "episodes": len(buffers),
        "steps": int(sum(len(buffer.rewards) for buffer in buffers)),
    }
