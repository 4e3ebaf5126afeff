"""bsuite sweeps: ids x agents x seeds, each run to bsuite's length with its CSV log, resumably.

``becca bsuite IDS|quick|full`` (:mod:`testbed.cli.bsuite`) calls :func:`run`. Each run is
one agent kind from one seed on one bsuite id (a ``bsuite:<id>`` world,
:mod:`worlds.bsuite_adapter`), run until bsuite's ``bsuite_num_episodes`` episodes have
ended; the cells go to the shared pool (:func:`testbed.pool.run_cells` on local cores, or
:func:`testbed.pool.run_ray`) through :func:`run_bsuite_cell`.

The agents: the step agents of :func:`becca.baselines.make_agent` (``becca``,
``becca-paper``, ``random``, ``qlearning``; ``qlearning`` only on the experiments with
discrete observations, :data:`worlds.bsuite_adapter.TABULAR`) and stable-baselines3's
``dqn`` and ``ppo`` (:mod:`testbed.bsuite_sb3`).

``OUT/`` holds:

- ``csv/<agent>-seed<seed>/bsuite_id_-_<experiment>-<index>.csv``: bsuite's own log of
  each run (true rewards), what bsuite's analysis reads. A rerun skips each run whose CSV
  is complete (its last row has bsuite's number of episodes) and runs the others again
  from their start.
- ``runs.csv``: a row per run that ended (:data:`RUN_COLUMNS`): steps, wall and CPU
  time, the median cost of a step, the mean agent reward over the second half, whether
  the CSV is complete, the error of a failed run.
- what :func:`testbed.bsuite_score.write_report` writes: ``scores.csv``, ``summary.md``,
  ``radar.png``, ``bar.png``.
"""

from __future__ import annotations

import csv
import datetime
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import bench, pool
from .cell import CellResult, agent_stats, finished_cell, make_pair

SB3_AGENTS = ("dqn", "ppo")
RUNS = "runs.csv"
CSV_DIR = "csv"
RUN_COLUMNS = (
    "bsuite_id", "agent", "seed", "steps", "episodes", "complete", "wall_seconds", "cpu_seconds",
    "ms_per_step", "agent_ms_per_step", "world_ms_per_step", "last_half_mean", "error", "revision",
    "date",
)  # fmt: skip
# Ids added to one per experiment in the quick set: memory_len at lengths 3, 10 and 30,
# deep_sea at sizes 20 and 30 (10 is deep_sea/0), umbrella_length at 5 and 20.
QUICK_EXTRA = (
    "memory_len/2", "memory_len/9", "memory_len/15", "deep_sea/5", "deep_sea/10",
    "umbrella_length/4", "umbrella_length/13",
)  # fmt: skip
# Longest chunk of one becca.run call, steps.
MAX_CHUNK = 100_000


def _sweep():
    from worlds.bsuite_adapter import _sweep

    return _sweep()


def quick_ids() -> list[str]:
    """One id per experiment (index 0) and :data:`QUICK_EXTRA`, in bsuite's order."""
    sweep = _sweep()
    firsts = [i for i in sweep.SWEEP if i.endswith(sweep.SEPARATOR + "0")]
    return firsts + [i for i in QUICK_EXTRA if i not in firsts]


def resolve_ids(names: Sequence[str]) -> list[str]:
    """The bsuite ids that ``names`` stand for: ``quick``, ``full`` (all 468), an experiment
    (all its ids) or an id; duplicates dropped, order kept. One-line ``ValueError`` otherwise."""
    from worlds.bsuite_adapter import parse_id

    sweep = _sweep()
    experiments = {i.split(sweep.SEPARATOR)[0] for i in sweep.SWEEP}
    ids: list[str] = []
    for name in names:
        for part in filter(None, str(name).replace(",", " ").split()):
            if part == "quick":
                ids += quick_ids()
            elif part == "full":
                ids += list(sweep.SWEEP)
            elif part in experiments:
                ids += [i for i in sweep.SWEEP if i.split(sweep.SEPARATOR)[0] == part]
            else:
                parse_id(part)  # a ValueError naming the valid form
                ids.append(part)
    if not ids:
        raise ValueError(
            "no bsuite ids given: expected quick, full, experiments or ids like deep_sea/0"
        )
    return list(dict.fromkeys(ids))


def applies(agent: str, bsuite_id: str) -> bool:
    """Whether ``agent`` runs on ``bsuite_id``: tabular Q-learning only where observations are discrete."""
    from worlds.bsuite_adapter import TABULAR, family

    return agent != "qlearning" or family(bsuite_id.split("/")[0]) in TABULAR


def csv_dir(out: Path, agent: str, seed: int) -> Path:
    """Where the CSV logs of ``agent`` from ``seed`` go."""
    return Path(out) / CSV_DIR / f"{agent}-seed{seed}"


def csv_path(out: Path, agent: str, seed: int, bsuite_id: str) -> Path:
    """bsuite's CSV log of one run (its logger's own file name)."""
    from bsuite.logging import csv_logging

    safe = bsuite_id.replace("/", csv_logging.SAFE_SEPARATOR)
    return csv_dir(out, agent, seed) / f"{csv_logging.BSUITE_PREFIX}{safe}.csv"


def logged_episodes(path: Path) -> int:
    """The last ``episode`` bsuite's CSV at ``path`` logged; 0 when there is none."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, csv.Error):
        return 0
    try:
        return max((int(float(row["episode"])) for row in rows), default=0)
    except (KeyError, ValueError):
        return 0


def is_complete(out: Path, agent: str, seed: int, bsuite_id: str) -> bool:
    """Whether the run's CSV logged bsuite's whole experiment (``bsuite_num_episodes`` episodes)."""
    from worlds.bsuite_adapter import num_episodes

    return logged_episodes(csv_path(out, agent, seed, bsuite_id)) >= num_episodes(bsuite_id)


def run_bsuite_cell(
    world: str,
    agent: str,
    seed: int,
    steps: int,
    *,
    options: dict[str, Any] | None = None,
    config: dict[str, Any] | None = None,
    callbacks: Sequence[Any] = (),
) -> CellResult:
    """Run ``agent`` from ``seed`` on the bsuite world ``world`` (``"bsuite:catch/0"``) until
    bsuite's episodes are done; ``steps`` is the run's upper bound (for failed cells' rows).

    ``options`` are the world's (``results_dir`` for the CSV log). A step agent runs with
    :func:`becca.run` in chunks, each no longer than the episodes left could take at the
    mean episode length so far (halved), so that it rarely steps past the end (the world
    idles then); ``callbacks`` see every step. ``dqn`` and ``ppo`` go to
    :func:`testbed.bsuite_sb3.run_sb3`. The result's ``steps`` counts bsuite's steps.
    """
    import becca

    if agent in SB3_AGENTS:
        from .bsuite_sb3 import run_sb3

        return run_sb3(world, agent, seed, steps, options=options, callbacks=callbacks)
    started, cpu_started = time.perf_counter(), time.process_time()
    world_obj, agent_obj, world_seed = make_pair(world, agent, seed, options=options, config=config)
    rewards, agent_seconds, world_seconds = [], [], []
    interrupted = False
    try:
        result = None
        while not world_obj.finished:
            left = world_obj.bsuite_num_episodes - world_obj.episodes
            if world_obj.episodes:
                mean_length = world_obj.env_steps / world_obj.episodes
                chunk = math.ceil(left * mean_length / 2)
            else:  # at most one episode
                chunk = steps // world_obj.bsuite_num_episodes
            chunk = max(1, min(chunk, MAX_CHUNK))
            start = None if result is None else (result.observation, result.reward)
            result = becca.run(
                agent_obj, world_obj, chunk, seed=world_seed, callbacks=callbacks, start=start
            )
            rewards.append(result.rewards)
            agent_seconds.append(result.agent_seconds)
            world_seconds.append(result.world_seconds)
            if result.interrupted:
                interrupted = True
                break
    finally:
        world_obj.close()
    real = world_obj.env_steps  # the steps past the end (the world idling) are left out
    rewards = np.concatenate(rewards)[:real] if rewards else np.zeros(0)
    agent_seconds = np.concatenate(agent_seconds)[:real] if agent_seconds else np.zeros(0)
    world_seconds = np.concatenate(world_seconds)[:real] if world_seconds else np.zeros(0)
    spec = {"world": world, "agent": agent, "seed": seed, "steps": steps, "options": options}
    return finished_cell(
        {**spec, "config": config},
        rewards,
        agent_seconds,
        world_seconds,
        started=started,
        cpu_started=cpu_started,
        interrupted=interrupted,
        stats=agent_stats(agent_obj),
    )


def read_runs(out: Path) -> list[dict[str, str]]:
    """The rows of ``OUT/runs.csv`` (the last row of each run), or [] when there is none."""
    path = Path(out) / RUNS
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    last = {(r["bsuite_id"], r["agent"], r["seed"]): r for r in rows}
    return list(last.values())


def _append_run(out: Path, row: dict[str, Any]) -> None:
    path = Path(out) / RUNS
    new = not path.exists()
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=RUN_COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow({key: row.get(key, "") for key in RUN_COLUMNS})
        f.flush()
        os.fsync(f.fileno())


def run(
    ids: Sequence[str],
    agents: Sequence[str],
    seeds: Sequence[int],
    out: str | os.PathLike,
    *,
    backend: str = "local",
    address: str | None = None,
    jobs: int | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Run every (id, agent, seed) whose CSV in ``out`` is not complete; return what was done.

    Cheap runs go first (by bsuite's bound on their steps), so an interrupted sweep has as
    many whole ids as it can. Returns ``{"ran", "skipped", "failed", "interrupted",
    "not_applicable", "out"}``; the report is :func:`testbed.bsuite_score.write_report`'s.
    """
    from worlds.bsuite_adapter import max_steps

    from .sweep.runner import BACKENDS, locked

    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    _check_agents(agents)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    out = out.resolve()
    todo, skipped, not_applicable = [], 0, 0
    for bsuite_id in ids:
        for agent in agents:
            if not applies(agent, bsuite_id):
                not_applicable += 1
                continue
            for seed in seeds:
                if is_complete(out, agent, seed, bsuite_id):
                    skipped += 1
                else:
                    todo.append((max_steps(bsuite_id), bsuite_id, agent, int(seed)))
    todo.sort(key=lambda t: t[0])
    specs = [
        {
            "world": f"bsuite:{bsuite_id}",
            "agent": agent,
            "seed": seed,
            "steps": bound,
            "options": {"results_dir": str(csv_dir(out, agent, seed))},
        }
        for bound, bsuite_id, agent, seed in todo
    ]
    revision = bench.revision()
    done = {"ran": 0, "failed": 0}

    def on_result(index: int, cell: CellResult) -> None:
        if cell.interrupted:
            return
        bsuite_id = cell.world.split(":", 1)[1]
        complete = is_complete(out, cell.agent, cell.seed, bsuite_id)
        done["ran"] += 1
        done["failed"] += bool(cell.error)
        row = {
            "bsuite_id": bsuite_id, "agent": cell.agent, "seed": cell.seed, "steps": cell.steps,
            "episodes": logged_episodes(csv_path(out, cell.agent, cell.seed, bsuite_id)),
            "complete": complete, "wall_seconds": _round(cell.wall_seconds),
            "cpu_seconds": _round(cell.cpu_seconds), "ms_per_step": _round(cell.ms_per_step, 5),
            "agent_ms_per_step": _round(cell.agent_ms_per_step, 5),
            "world_ms_per_step": _round(cell.world_ms_per_step, 5),
            "last_half_mean": _round(cell.last_half_mean, 5), "error": cell.error or "",
            "revision": revision or "", "date": datetime.datetime.now().isoformat(timespec="seconds"),
        }  # fmt: skip
        _append_run(out, row)
        if progress:
            print(
                f"bsuite: {bsuite_id} {cell.agent} seed {cell.seed}: {cell.steps} steps, "
                f"{cell.wall_seconds:.0f} s" + (f", failed: {cell.error}" if cell.error else ""),
                file=sys.stderr,
                flush=True,
            )

    interrupted = False
    with locked(out, "bsuite"):
        if progress and skipped:
            print(f"bsuite: {skipped} runs already complete in {out}", file=sys.stderr)
        try:
            if not specs:
                pass
            elif backend == "local":
                _, interrupted = pool.run_cells(
                    specs, jobs=jobs, on_result=on_result, cell=run_bsuite_cell
                )
            else:
                interrupted = pool.run_ray(
                    specs, on_result, address=address, jobs=jobs, cell=run_bsuite_cell
                )
        except KeyboardInterrupt:
            interrupted = True
    return {
        "ran": done["ran"],
        "skipped": skipped,
        "failed": done["failed"],
        "interrupted": interrupted,
        "not_applicable": not_applicable,
        "out": out,
    }


def _check_agents(agents: Sequence[str]) -> None:
    from becca.baselines import KINDS

    known = [k for k in KINDS if k != "expert"] + list(SB3_AGENTS)
    for agent in agents:
        if agent not in known:
            raise ValueError(
                f"unknown agent {agent!r} for bsuite; expected one of {', '.join(known)}"
            )


def _round(value: float, digits: int = 3) -> float | str:
    return (
        ""
        if value is None or (isinstance(value, float) and math.isnan(value))
        else round(value, digits)
    )
