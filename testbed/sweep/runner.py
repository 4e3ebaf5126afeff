"""Running a sweep: the cells not yet in its table, on a local pool or Ray, resumably (:func:`run`)."""

from __future__ import annotations

import contextlib
import datetime
import fcntl
import json
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from becca.files import atomic_write

from .. import bench, pool
from ..cell import CellResult
from .spec import Sweep, _is_int
from .summary import plot_summary
from .table import (
    HEAD_COLUMNS,
    TAIL_COLUMNS,
    _cell_row,
    _setting_columns,
    _Table,
    normalize,
    read_table,
)

TABLE, PLOT, META, LOGS, LOCK = "results.csv", "summary.png", "sweep.json", "logs", ".sweep.lock"


@contextlib.contextmanager
def locked(out: Path, name: str):
    """Hold ``out/.sweep.lock`` (an exclusive ``flock``) while a sweep writes to ``out``.

    A second sweep on the same directory waits for the first, saying which process holds
    it, then runs what is left: two sweeps never write one table at once. The lock goes
    with the process that holds it, however it ends (even by SIGKILL).
    """
    with open(out / LOCK, "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "another sweep"
            print(f"sweep: {out} is in use by {holder}; waiting for it to end", file=sys.stderr)
            fcntl.flock(f, fcntl.LOCK_EX)
        f.seek(0)
        f.truncate()
        since = datetime.datetime.now().isoformat(timespec="seconds")
        f.write(f"process {os.getpid()} (sweep {name!r}, since {since})\n")
        f.flush()
        yield


@dataclass
class SweepResult:
    """What :func:`run` did: ``rows`` of the sweep's cells in sweep order (missing: cells not run
    because of a Ctrl-C), counts of cells ``ran``, ``skipped`` (finished before) and ``failed``,
    whether it was ``interrupted``, where the outputs are, and the wall-clock time."""

    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    failed: int
    interrupted: bool
    out: Path
    table: Path
    plot: Path | None
    wall_seconds: float
    backend: str


BACKENDS = ("local", "ray")


def default_out(sweep: Sweep) -> Path:
    return (
        sweep.out
        if sweep.out is not None
        else Path("out") / "sweeps" / re.sub(r"[^A-Za-z0-9_.-]+", "_", sweep.name)
    )


def run(
    sweep: Sweep,
    out: str | os.PathLike | None = None,
    *,
    backend: str = "local",
    address: str | None = None,
    jobs: int | None = None,
    progress: bool = False,
) -> SweepResult:
    """Run the cells of ``sweep`` that ``out/results.csv`` does not hold yet; write the table and the plot.

    ``backend="local"`` runs them on ``jobs`` processes here (default: one per core);
    ``backend="ray"`` as Ray tasks of one CPU each, on the cluster at ``address`` (or
    ``RAY_ADDRESS``), on a Ray already initialized in this process, or else on a Ray
    started here with ``jobs`` CPUs. ``out`` defaults to the file's ``out`` or
    ``out/sweeps/<name>``. Ctrl-C stops the sweep: running cells are dropped, the
    finished ones are in the table, and a rerun goes on from there.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if jobs is not None and (not _is_int(jobs) or jobs < 1):
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    if address is not None and backend != "ray":
        raise ValueError("an address is for the ray backend only")
    started = time.perf_counter()
    out = Path(out) if out is not None else default_out(sweep)
    out.mkdir(parents=True, exist_ok=True)
    out = out.resolve()  # workers (Ray workers on other nodes) see absolute paths
    with locked(out, sweep.name):
        return _run_locked(sweep, out, backend, address, jobs, progress, started)


def _run_locked(sweep, out, backend, address, jobs, progress, started) -> SweepResult:
    table_path = out / TABLE

    rows = {row["key"]: row for row in read_table(table_path)}
    for cell in sweep.cells:
        if cell.key in rows:  # the same run, asked for now or added as a reference
            rows[cell.key]["reference"] = cell.reference
    todo = [cell for cell in sweep.cells if cell.key not in rows or rows[cell.key]["error"]]
    skipped = len(sweep.cells) - len(todo)
    logs = out / LOGS
    if sweep.record and any(not cell.reference for cell in todo):
        logs.mkdir(exist_ok=True)
    specs, log_paths = [], []
    for cell in todo:
        spec = {
            "world": cell.world,
            "agent": cell.agent,
            "seed": cell.seed,
            "steps": cell.steps,
            "options": cell.options,
            "config": cell.config,
        }
        log = str(logs / cell.log_name()) if sweep.record and not cell.reference else None
        if log is not None:
            # The key is unique, so a log at this path is from a run of this cell that never finished.
            metadata = {
                "sweep": sweep.name,
                "sweep_key": cell.key,
                "run_seed": cell.seed,
                "agent": cell.agent,
                "config_overrides": cell.config,
            }
            spec |= {"record": log, "record_options": {"force": True, "metadata": metadata}}
        specs.append(spec)
        log_paths.append(log)

    order = [cell.key for cell in sweep.cells]

    def ordered() -> list[dict[str, Any]]:
        ours = set(order)
        return [rows[k] for k in order if k in rows] + [r for k, r in rows.items() if k not in ours]

    settings = [(r["options"], r["config"]) for r in rows.values()] + [
        (c.options, c.config) for c in sweep.cells
    ]
    table = _Table(table_path, [*HEAD_COLUMNS, *_setting_columns(settings), *TAIL_COLUMNS])
    table.rewrite(ordered())
    revision = bench.revision()
    fresh: dict[str, dict[str, Any]] = {}  # rows of the cells run now
    bar = None
    if progress and todo:
        from testbed.progress import cell_progress

        bar = cell_progress(len(todo), f"sweep {sweep.name}")
        if skipped:
            bar.write(
                f"sweep: {skipped} of {len(sweep.cells)} cells already done in {table_path}",
                file=sys.stderr,
            )

    def on_result(index: int, result: CellResult) -> None:
        if result.interrupted:
            return  # not finished: run again next time
        row = _cell_row(todo[index], result, log=log_paths[index], revision=revision)
        # In `rows` first: wherever a Ctrl-C lands from here on, the final rewrite has this row.
        fresh[row["key"]] = rows[row["key"]] = row
        table.append(row)
        if bar is not None:
            failed = sum(1 for r in fresh.values() if r["error"])
            bar.update(1)
            bar.set_postfix_str(
                f"{row['world']}/{row['agent']}/{row['seed']}"
                + (f", {failed} failed" if failed else "")
            )

    interrupted = False
    try:
        if not todo:
            pass
        elif backend == "local":
            _, interrupted = pool.run_cells(specs, jobs=jobs, on_result=on_result)
        else:
            interrupted = pool.run_ray(specs, on_result, address=address, jobs=jobs)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
        for row in read_table(table_path):  # a finished cell on disk is never dropped
            rows.setdefault(row["key"], row)
        final = ordered()
        normalize(final)
        table.rewrite(final)
        table.close()

    ours = [rows[k] for k in order if k in rows]
    plot = plot_summary(ours, out / PLOT, title=sweep.name) if ours else None
    failed = sum(1 for r in fresh.values() if r["error"])
    result = SweepResult(
        ours,
        len(fresh),
        skipped,
        failed,
        interrupted,
        out,
        table_path,
        plot,
        time.perf_counter() - started,
        backend,
    )
    _write_meta(sweep, result, jobs=jobs, address=address, revision=revision)
    return result


def _write_meta(
    sweep: Sweep,
    result: SweepResult,
    *,
    jobs: int | None,
    address: str | None,
    revision: str | None,
) -> None:
    meta = {
        "name": sweep.name, "source": sweep.source, "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "backend": result.backend, "address": address, "jobs": jobs or os.cpu_count(), "cells": len(sweep.cells),
        "ran": result.ran, "skipped": result.skipped, "failed": result.failed, "interrupted": result.interrupted,
        "wall_seconds": result.wall_seconds, "revision": revision, "command": " ".join(["becca", *sys.argv[1:]]) if Path(sys.argv[0]).name == "becca" else None,
        "spec": sweep.spec,
    }  # fmt: skip
    with atomic_write(result.out / META, "sweep metadata") as f:
        f.write((json.dumps(meta, indent=1, default=str) + "\n").encode())
