"""The results table of a sweep (``results.csv``): one row per cell, appended as cells end, read back on resume."""

from __future__ import annotations

import csv
import datetime
import io
import json
import math
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from becca.files import atomic_write

from .. import bench
from ..cell import CellResult
from .spec import Cell, _canonical

FINAL_FRACTION = 0.1
"""``final`` is the mean reward over the last tenth of a run's steps."""

HEAD_COLUMNS = ("key", "world", "agent", "seed", "steps", "reference")
TAIL_COLUMNS = (
    "last_half_mean", "mean", "final", "normalized", "flat_reward", "ms_per_step", "agent_ms_per_step", "world_ms_per_step",
    "wall_seconds", "cpu_seconds", "stats", "options", "config", "log", "error", "finished", "revision",
)  # fmt: skip
FLOAT_COLUMNS = (
    "last_half_mean",
    "mean",
    "final",
    "normalized",
    "flat_reward",
    "ms_per_step",
    "agent_ms_per_step",
    "world_ms_per_step",
    "wall_seconds",
    "cpu_seconds",
)
TIMING_COLUMNS = (
    "ms_per_step",
    "agent_ms_per_step",
    "world_ms_per_step",
    "wall_seconds",
    "cpu_seconds",
    "finished",
)
"""Columns that differ between two runs of the same cell (the rest are reproducible)."""


def _cell_row(
    cell: Cell, result: CellResult, *, log: str | None, revision: str | None
) -> dict[str, Any]:
    """The table row of ``cell`` from :func:`testbed.cell.run_cell`'s result (or a failed cell's)."""
    failed = bool(result.error)
    row: dict[str, Any] = {
        "key": cell.key, "world": cell.world, "agent": cell.agent, "seed": cell.seed, "steps": cell.steps,
        "reference": cell.reference, "options": dict(cell.options), "config": cell.config, "stats": result.stats or {},
        "log": None if failed else log, "error": result.error or None, "revision": revision,
        "finished": datetime.datetime.now().isoformat(timespec="seconds"),
    }  # fmt: skip
    for name in FLOAT_COLUMNS:
        value = getattr(result, name, math.nan)
        row[name] = math.nan if failed or value is None else float(value)
    if not failed:
        row["final"] = _final(result.curve, result.curve_steps)
    return row


def _final(curve: Sequence[float], ends: Sequence[int]) -> float:
    """Mean reward over the last :data:`FINAL_FRACTION` of the steps, from a run's curve (window means)."""
    means, ends = np.asarray(curve, dtype=float), np.asarray(ends, dtype=np.int64)
    if ends.size == 0:
        return math.nan
    lengths = np.diff(ends, prepend=0)
    last = ends > ends[-1] * (1 - FINAL_FRACTION)
    last[-1] = True
    return float(np.sum(means[last] * lengths[last]) / np.sum(lengths[last]))


def _text(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list)):
        return _canonical(value)
    return str(value)


def _setting_columns(settings: Iterable[tuple[dict[str, Any], dict[str, Any] | None]]) -> list[str]:
    """``opt.NAME`` for every world option and ``cfg.NAME`` for every config override of (options, config) pairs."""
    options, config = {}, {}
    for opts, cfg in settings:
        options.update(dict.fromkeys(f"opt.{k}" for k in opts))
        config.update(dict.fromkeys(f"cfg.{k}" for k in cfg or {}))
    return [*options, *config]


def _csv_line(row: dict[str, Any], columns: Sequence[str]) -> str:
    values = {
        **{f"opt.{k}": v for k, v in row["options"].items()},
        **{f"cfg.{k}": v for k, v in (row["config"] or {}).items()},
        **row,
    }
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow([_text(values.get(c)) for c in columns])
    return buffer.getvalue()


def _parse_row(record: dict[str, str]) -> dict[str, Any]:
    row: dict[str, Any] = {"key": record["key"], "world": record["world"], "agent": record["agent"]}
    row["seed"], row["steps"] = int(record["seed"]), int(record["steps"])
    row["reference"] = {"true": True, "false": False}[record["reference"]]
    for name in FLOAT_COLUMNS:
        row[name] = float(record[name]) if record.get(name) else math.nan
    row["options"] = json.loads(record["options"]) if record.get("options") else {}
    row["config"] = json.loads(record["config"]) if record.get("config") else None
    row["stats"] = json.loads(record["stats"]) if record.get("stats") else {}
    for name in ("log", "error", "finished", "revision"):
        row[name] = record.get(name) or None
    return row


def read_table(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The rows of a sweep's ``results.csv``, typed (NaN for an empty number, None for an empty text).

    A missing file has no rows. A last line cut off mid-write (the process was killed) is
    dropped with a warning; when a key has several rows (a failed cell rerun) the last
    one counts. Raises ``ValueError`` naming the file and line for any other damage.
    """
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as f:
        text = f.read()
    if text and not text.endswith("\n"):
        print(f"sweep: {path}: dropping the last line, cut off mid-write", file=sys.stderr)
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text, newline=""))
    missing = [
        c
        for c in (*HEAD_COLUMNS, "options", "config", "error")
        if c not in (reader.fieldnames or [])
    ]
    if text and missing:
        raise ValueError(f"{path}: not a sweep table, it has no column {missing[0]!r}")
    rows: dict[str, dict[str, Any]] = {}
    for record in reader:
        try:
            if None in record or None in record.values():
                raise ValueError(f"expected {len(reader.fieldnames)} fields")
            row = _parse_row(record)
        except (ValueError, KeyError, json.JSONDecodeError) as error:
            raise ValueError(f"{path} line {reader.line_num}: bad row ({error})") from None
        rows.pop(row["key"], None)
        rows[row["key"]] = row
    return list(rows.values())


class _Table:
    """``results.csv``, written row by row as cells end, and rewritten whole through a temporary file."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path, self.columns, self.file = path, list(columns), None

    def rewrite(self, rows: Iterable[dict[str, Any]]) -> None:
        """Replace the file with ``rows`` atomically (a temporary of its own name, renamed over it)."""
        if self.file is not None:
            self.file.close()
        text = io.StringIO(newline="")
        csv.writer(text, lineterminator="\n").writerow(self.columns)
        text.writelines(_csv_line(row, self.columns) for row in rows)
        with atomic_write(self.path, "sweep table") as f:
            f.write(text.getvalue().encode())
        self.file = open(self.path, "a", newline="")

    def append(self, row: dict[str, Any]) -> None:
        self.file.write(_csv_line(row, self.columns))  # one write of one whole line
        self.file.flush()
        os.fsync(self.file.fileno())

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None


def normalize(rows: Sequence[dict[str, Any]]) -> None:
    """Set each row's ``normalized`` score in place, against the random and expert rows of its group
    (same world, options and steps; see :func:`testbed.bench.normalized_scores`)."""
    cells = [
        {"world": _canonical([r["world"], r["options"], r["steps"]]), "agent": r["agent"], "seed": r["seed"], "last_half_mean": r["last_half_mean"],
         "steps": 0 if r["error"] or math.isnan(r["last_half_mean"]) else r["steps"], "error": r["error"]}
        for r in rows
    ]  # fmt: skip
    for row, score in zip(rows, bench.normalized_scores(cells)):
        row["normalized"] = score
