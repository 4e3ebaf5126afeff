"""One cell of a benchmark or a sweep: one agent kind in one world from one seed, run and scored.

:func:`run_cell` builds the world by name and the agent by kind in the calling process
(so that it works in a fresh worker process), runs them with :func:`becca.run` and
returns a :class:`CellResult`; :func:`failed_cell` is the result of a cell that raised.
:func:`split_seed` derives the world's and the agent's seeds from the cell's seed,
:func:`learning_curve` downsamples the rewards, :func:`agent_stats` reads the agent's
counts.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from testbed.progress import flat_reward

CURVE_POINTS = 100


def split_seed(seed: int | None) -> tuple[int | None, int | None]:
    """Independent (world seed, agent seed) derived from one run seed; (None, None) for None.

    The world and the agent must not draw from identically seeded generators, or a
    random agent's choices would be correlated with the world's random jumps.
    """
    if seed is None:
        return None, None
    world, agent = np.random.SeedSequence(int(seed)).spawn(2)
    return int(world.generate_state(1)[0]), int(agent.generate_state(1)[0])


def check_steps(steps: int, n_actions: int) -> None:
    """``ValueError`` when a run of ``steps`` steps would not fit its record in this machine's memory.

    :func:`becca.run` keeps 8 bytes a step for the reward and each timing and 8 per action
    element (``8 * (3 + n_actions)`` bytes a step); ``becca run --steps`` and a sweep's
    ``steps`` are held to that bound before the first step; the caller names the setting.
    """
    per_step = 8 * (3 + n_actions)
    try:
        memory = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        memory = 2**40
    if steps * per_step > memory:
        raise ValueError(
            f"the run's record would take {steps * per_step / 2**30:.0f} GiB, "
            f"more than this machine's {memory / 2**30:.0f} GiB of memory; "
            f"at most {memory // per_step} steps here"
        )


def learning_curve(
    rewards: Sequence[float], points: int = CURVE_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """Downsample a reward sequence to at most ``points`` window means.

    Returns (ends, means): ``means[i]`` is the mean reward of the steps in window ``i``
    (equal consecutive windows covering the whole run) and ``ends[i]`` the number of
    steps completed at the window's end.
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    n = rewards.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    edges = np.linspace(0, n, min(points, n) + 1).astype(np.int64)
    means = np.add.reduceat(rewards, edges[:-1]) / np.diff(edges)
    return edges[1:], means


def agent_stats(agent: Any) -> dict[str, int]:
    """Counts an agent reports about what it has built: its ``summary()`` without ``steps``.

    BECCA: groups, features, model pairs; ``{}`` for the baselines, which build nothing
    to count.
    """
    return {
        str(k): int(v)
        for k, v in agent.summary().items()
        if k != "steps" and isinstance(v, (int, np.integer)) and not isinstance(v, bool)
    }


def make_pair(
    world_name: str,
    agent_kind: str,
    seed: int | None,
    *,
    options: dict[str, Any] | None = None,
    config: dict[str, Any] | None = None,
):
    """Build the world ``world_name`` (with ``options``) and an agent of ``agent_kind`` for it.

    Returns (world, agent, world_seed). The agent kinds are those of
    :func:`becca.baselines.make_agent`; ``config`` (a dict of :class:`becca.Config`
    fields) applies to the BECCA agent only.
    """
    import worlds
    from becca.baselines import make_agent

    world_seed, agent_seed = split_seed(seed)
    world = worlds.make(world_name, **(options or {}))
    try:
        if config is not None:
            if agent_kind != "becca":
                raise ValueError(
                    f"agent config applies to the becca agent only, not to {agent_kind!r}"
                )
            from becca import Config

            agent = make_agent(agent_kind, world, seed=agent_seed, config=Config(**config))
        else:
            agent = make_agent(agent_kind, world, seed=agent_seed)
    except BaseException:
        world.close()
        raise
    return world, agent, world_seed


@dataclass
class CellResult:
    """What one cell did. ``as_dict()`` is its JSON-ready form (the ``cells`` of ``results.json``).

    ``steps`` is the number of steps completed (0 for a failed cell), of ``steps_requested``;
    ``last_half_mean`` and ``mean`` are mean rewards per step (second half, whole run);
    ``ms_per_step`` is the median wall-clock cost of a step, agent and world together, and
    ``agent_ms_per_step`` / ``world_ms_per_step`` the medians of each part; ``wall_seconds``
    and ``cpu_seconds`` what the whole cell took in its process (building the world and
    agent included); ``curve`` and ``curve_steps`` the learning curve
    (:func:`learning_curve`); ``stats`` the agent's counts (:func:`agent_stats`);
    ``interrupted`` whether Ctrl-C cut the run short; ``flat_reward`` the reward when it did not
    change over the first :data:`testbed.progress.FLAT_STEPS` steps, else None; ``error`` the
    message of a failed cell (whose other results are NaN or empty), else None.
    """

    world: str
    agent: str
    seed: int
    steps: int
    steps_requested: int
    options: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] | None = None
    last_half_mean: float = math.nan
    mean: float = math.nan
    ms_per_step: float = math.nan
    agent_ms_per_step: float = math.nan
    world_ms_per_step: float = math.nan
    wall_seconds: float = math.nan
    cpu_seconds: float = math.nan
    interrupted: bool = False
    curve: list[float] = field(default_factory=list)
    curve_steps: list[int] = field(default_factory=list)
    stats: dict[str, int] = field(default_factory=dict)
    flat_reward: float | None = None
    error: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON-ready dict; a failed cell keeps only what it knows (world, agent, seed,
        steps, steps_requested, options, error)."""
        values = dataclasses.asdict(self)
        if self.error is not None:
            return {key: values[key] for key in _FAILED_KEYS}
        return values


_FAILED_KEYS = ("world", "agent", "seed", "steps", "steps_requested", "options", "error")


def run_cell(
    world: str,
    agent: str,
    seed: int,
    steps: int,
    *,
    options: dict[str, Any] | None = None,
    config: dict[str, Any] | None = None,
    curve_points: int = CURVE_POINTS,
    callbacks: Sequence[Any] = (),
    record: str | None = None,
    record_options: dict[str, Any] | None = None,
) -> CellResult:
    """Run one agent kind in one world from one seed for ``steps`` steps; return its :class:`CellResult`.

    Builds the world by name in the calling process (so it works in a fresh worker),
    runs it with ``callbacks`` (:class:`becca.Callback`), recording it to the MCAP file
    ``record`` (a :class:`testbed.logs.Recorder` made with ``record_options``) when given.
    """
    import becca

    started, cpu_started = time.perf_counter(), time.process_time()
    world_obj, agent_obj, world_seed = make_pair(world, agent, seed, options=options, config=config)
    try:
        callbacks = list(callbacks)
        if record is not None:
            from testbed.logs import Recorder

            callbacks.append(Recorder(record, **(record_options or {})))
        result = becca.run(agent_obj, world_obj, steps, seed=world_seed, callbacks=callbacks)
    finally:
        world_obj.close()
    spec = {"world": world, "agent": agent, "seed": seed, "steps": steps, "options": options}
    return finished_cell(
        {**spec, "config": config},
        result.rewards,
        result.agent_seconds,
        result.world_seconds,
        started=started,
        cpu_started=cpu_started,
        interrupted=result.interrupted,
        stats=agent_stats(agent_obj),
        curve_points=curve_points,
    )


def finished_cell(
    spec: dict[str, Any],
    rewards: np.ndarray,
    agent_seconds: np.ndarray,
    world_seconds: np.ndarray,
    *,
    started: float,
    cpu_started: float,
    interrupted: bool,
    stats: dict[str, int],
    curve_points: int = CURVE_POINTS,
) -> CellResult:
    """The :class:`CellResult` of the cell ``spec`` (keyword arguments of :func:`run_cell`) that
    ran: from its per-step rewards and agent and world seconds, the ``time.perf_counter()`` and
    ``time.process_time()`` it started at, whether it was interrupted and the agent's counts."""
    ends, means = learning_curve(rewards, curve_points)
    n = int(np.asarray(rewards).shape[0])
    config = spec.get("config")
    return CellResult(
        world=spec["world"],
        agent=spec["agent"],
        seed=int(spec["seed"]),
        steps=n,
        steps_requested=int(spec["steps"]),
        options=dict(spec.get("options") or {}),
        config=dict(config) if config is not None else None,
        last_half_mean=float(rewards[n // 2 :].mean()) if n else math.nan,
        mean=float(rewards.mean()) if n else math.nan,
        ms_per_step=float(np.median(agent_seconds + world_seconds) * 1e3) if n else math.nan,
        agent_ms_per_step=float(np.median(agent_seconds) * 1e3) if n else math.nan,
        world_ms_per_step=float(np.median(world_seconds) * 1e3) if n else math.nan,
        wall_seconds=time.perf_counter() - started,
        cpu_seconds=time.process_time() - cpu_started,
        interrupted=interrupted,
        curve=means.tolist(),
        curve_steps=ends.tolist(),
        stats=stats,
        flat_reward=flat_reward(rewards),
    )


def failed_cell(spec: dict[str, Any], error: BaseException) -> CellResult:
    """The result of the cell ``spec`` (keyword arguments of :func:`run_cell`) that raised ``error``."""
    return CellResult(
        world=spec["world"],
        agent=spec["agent"],
        seed=int(spec["seed"]),
        steps=0,
        steps_requested=int(spec["steps"]),
        options=dict(spec.get("options") or {}),
        error=f"{type(error).__name__}: {error}",
    )
