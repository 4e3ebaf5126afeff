"""Sweeps: grids of worlds, agents, seeds and settings, described in a TOML file, run resumably.

A sweep file (``becca sweep FILE``; examples in ``examples/sweeps/``)::

    name = "exploration"     # optional, default: the file's stem
    steps = 3000             # steps per run: an integer >= 2, or a list or range of them (swept)
    seeds = 10               # N (seeds 0..N-1), a list of integers >= 0, or a range
    agents = ["becca"]       # agent kinds of becca.baselines.make_agent (default ["becca"])
    record = false           # record each swept run to OUT/logs/*.mcap (default false)
    reference = true         # add the random and expert runs normalized scores need (default true)
    out = "out/sweeps/exploration"   # optional, relative to the current directory; --out overrides

    [[worlds]]               # or simply: worlds = ["grid_1D", "fruit"]
    name = "grid_1D"
    options = { jump_fraction = [0.0, 0.1] }      # world options (worlds.make)

    [config]                 # becca.Config overrides, for the becca agent only
    exploration = { start = 0.05, stop = 0.4, num = 8 }
    planner = ["pair", "value"]

A list or a range is swept; any other value is fixed. A range is ``{start, stop, step}``
(``start, start + step, ...`` while short of ``stop``, like Python's ``range``; ``step``
defaults to 1 between integers) or
``{start, stop, num}`` (``num >= 2`` evenly spaced values from ``start`` to ``stop``
inclusive; add ``log = true`` for log spacing). Ranges of integers give integers; other
values are rounded to 12 significant digits (0.3, not 0.30000000000000004). An
option whose value is itself a list is written as a list of one list: ``[[1, 2]]``.

A *cell* is one run: a world with one combination of its options, one agent (for
BECCA, one combination of the config overrides), one seed, one step count. Each cell
is keyed by a hash of exactly those settings (:attr:`Cell.key`). Besides the cells the
file asks for, the sweep adds a random and an expert run of every world, option
combination, step count and seed (when the world has an expert), unless the file asks
for those agents itself; a cell's normalized score is
``(last-half reward - random) / (expert - random)`` against them
(:func:`testbed.bench.normalized_scores`).

:func:`run` runs the cells not already finished, on a local process pool
(:func:`testbed.bench.run_cells`) or as Ray tasks, and keeps in ``OUT/``:

- ``results.csv``: one row per cell (:data:`HEAD_COLUMNS`, one ``opt.NAME`` column per
  world option and one ``cfg.NAME`` per config override, :data:`TAIL_COLUMNS`). Each
  cell's row is appended and flushed to disk as it ends, so a Ctrl-C or a crash keeps
  every finished cell; normalized scores are filled in when the sweep ends, by
  rewriting the file through a temporary file and ``os.replace``. A rerun skips the
  cells whose key has a row without an error, and reruns the failed ones. The key
  leaves out the code: after changing the agent, rerun into a new ``OUT`` to start
  over (each row names the ``revision`` it ran at).
- ``summary.png``: the score against each swept setting, spread over seeds.
- ``sweep.json``: what was run, when, where, from which file and revision.
- ``logs/``: one MCAP file per swept cell (not the reference runs) when ``record = true``.

The scores of a row: ``last_half_mean`` (mean reward per step over the second half of
the run), ``mean`` (over the whole run), ``final`` (over its last tenth) and
``normalized``; ``ms_per_step`` is the median wall-clock time of a step, agent and world
(:func:`testbed.bench.run_cell`), ``wall_seconds`` and ``cpu_seconds`` what the whole cell
took (building the world and agent included); ``stats`` the agent's counts (groups,
features, pairs).
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import hashlib
import io
import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from . import bench

TOP_KEYS = ("name", "steps", "seeds", "agents", "worlds", "config", "record", "reference", "out")
WORLD_KEYS = ("name", "options")
RANGE_KEYS = ("start", "stop", "step", "num", "log")
MAX_CELLS = 100_000
FINAL_FRACTION = 0.1
"""``final`` is the mean reward over the last tenth of a run's steps."""

HEAD_COLUMNS = ("key", "world", "agent", "seed", "steps", "reference")
TAIL_COLUMNS = (
    "last_half_mean", "mean", "final", "normalized", "ms_per_step", "agent_ms_per_step", "world_ms_per_step",
    "wall_seconds", "cpu_seconds", "stats", "options", "config", "log", "error", "finished", "revision",
)  # fmt: skip
FLOAT_COLUMNS = (
    "last_half_mean",
    "mean",
    "final",
    "normalized",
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

TABLE, PLOT, META, LOGS = "results.csv", "summary.png", "sweep.json", "logs"


class SweepFileError(ValueError):
    """A sweep file that cannot be run: names the file and the key that is wrong."""

    def __init__(self, source: str, key: str | None, message: str) -> None:
        self.source, self.key = source, key
        super().__init__(f"sweep file {source}: " + (f"key {key!r}: " if key else "") + message)


# The cells -----------------------------------------------------------------------------------


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class Cell:
    """One run of a sweep: ``agent`` in ``world`` (built with ``options``) from ``seed`` for ``steps`` steps.

    ``config`` holds the :class:`becca.Config` overrides of a becca cell ({} for the
    defaults) and is None for other agents; ``reference`` marks a random or expert run
    the sweep added for normalized scores.
    """

    world: str
    agent: str
    seed: int
    steps: int
    options: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] | None = None
    reference: bool = False

    @property
    def settings(self) -> dict[str, Any]:
        """Everything that determines the run's outcome (the ``reference`` flag does not)."""
        return {
            "world": self.world,
            "options": self.options,
            "agent": self.agent,
            "seed": self.seed,
            "steps": self.steps,
            "config": self.config,
        }

    @property
    def key(self) -> str:
        """A stable 16-hex-digit hash of :attr:`settings`: same settings, same key, in any process or session."""
        return hashlib.sha256(_canonical(self.settings).encode()).hexdigest()[:16]

    @property
    def group(self) -> str:
        """The runs this cell's normalized score is taken against: same world, options and steps."""
        return _canonical([self.world, self.options, self.steps])

    def log_name(self) -> str:
        return f"{re.sub(r'[^A-Za-z0-9_.-]+', '_', self.world)}-{self.agent}-seed{self.seed}-{self.key}.mcap"


@dataclass(frozen=True)
class Sweep:
    """A parsed, validated sweep file: its cells in order, and how to run them."""

    name: str
    cells: tuple[Cell, ...]
    record: bool = False
    out: Path | None = None
    source: str = "<sweep>"
    spec: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.cells)


def load(path: str | os.PathLike) -> Sweep:
    """Read and validate the sweep file ``path``; :class:`SweepFileError` names the file and the key at fault."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SweepFileError(str(path), None, "no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SweepFileError(str(path), None, f"cannot read it ({error})") from None
    except tomllib.TOMLDecodeError as error:
        raise SweepFileError(str(path), None, f"not valid TOML: {error}") from None
    return parse(data, source=str(path), default_name=path.stem)


def parse(
    data: dict[str, Any],
    *,
    source: str = "<sweep>",
    default_name: str = "sweep",
    check_worlds: bool = True,
) -> Sweep:
    """Validate the contents of a sweep file (a dict, as ``tomllib`` reads it) and expand it into cells.

    With ``check_worlds`` every world is built once with each combination of its options
    (so a bad world name or option is reported now, naming its key, rather than by every
    cell) and asked whether it has an expert.
    """
    from becca.baselines import KINDS

    def fail(key: str | None, message: str) -> SweepFileError:
        return SweepFileError(source, key, message)

    if not isinstance(data, dict):
        raise fail(None, f"expected a table of keys, got {type(data).__name__}")
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        raise fail(unknown[0], f"unknown key; the keys of a sweep file are: {', '.join(TOP_KEYS)}")

    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise fail("name", f"expected a non-empty string, got {name!r}")
    record = _boolean(data.get("record", False), "record", fail)
    reference = _boolean(data.get("reference", True), "reference", fail)
    out = data.get("out")
    if out is not None and (not isinstance(out, str) or not out.strip()):
        raise fail("out", f"expected a directory path (a string), got {out!r}")

    if "steps" not in data:
        raise fail(
            "steps", "missing: give the steps per run, an integer >= 2 (or a list or range of them)"
        )
    steps = _values(data["steps"], "steps", fail)
    for value in steps:
        if not _is_int(value) or value < 2:
            raise fail("steps", f"expected integers >= 2, got {value!r}")

    seeds_value = data.get("seeds", 1)
    if _is_int(seeds_value):
        if seeds_value < 1:
            raise fail("seeds", f"a number of seeds must be >= 1, got {seeds_value}")
        seeds = list(range(seeds_value))
    else:
        seeds = _values(seeds_value, "seeds", fail, scalar=False)
        for value in seeds:
            if not _is_int(value) or value < 0:
                raise fail("seeds", f"expected integers >= 0, got {value!r}")

    agents_value = data.get("agents", ["becca"])
    agents = [agents_value] if isinstance(agents_value, str) else agents_value
    if not isinstance(agents, list) or not agents:
        raise fail(
            "agents",
            f"expected a non-empty list of agent kinds ({', '.join(KINDS)}), got {agents_value!r}",
        )
    for i, agent in enumerate(agents):
        if agent not in KINDS:
            raise fail(
                f"agents[{i}]", f"unknown agent kind {agent!r}; known kinds: {', '.join(KINDS)}"
            )
    if len(set(agents)) != len(agents):
        raise fail("agents", f"an agent kind appears twice in {agents}")

    config_value = data.get("config", {})
    if not isinstance(config_value, dict):
        raise fail("config", f"expected a table of becca.Config fields, got {config_value!r}")
    config_axes = _config_axes(config_value, fail)
    if config_axes and "becca" not in agents:
        raise fail(
            "config", "Config overrides apply to the becca agent, but 'agents' has no 'becca'"
        )

    if "worlds" not in data:
        raise fail(
            "worlds",
            "missing: give a list of world names, or [[worlds]] tables with name and options",
        )
    world_axes = _world_axes(data["worlds"], fail)

    cells: dict[str, Cell] = {}

    def add(cell: Cell) -> None:
        cells.setdefault(cell.key, cell)

    config_combos = _product(config_axes)
    for i, (world, option_axes) in enumerate(world_axes):
        for options in _product(option_axes):
            has_expert = (
                _check_world(world, options, i, bool(option_axes), fail) if check_worlds else True
            )
            for n_steps in steps:
                for agent in agents:
                    for config in config_combos if agent == "becca" else [None]:
                        for seed in seeds:
                            add(Cell(world, agent, int(seed), int(n_steps), options, config))
                for kind in ("random", "expert") if reference else ():
                    if kind not in agents and (kind != "expert" or has_expert):
                        for seed in seeds:
                            add(Cell(world, kind, int(seed), int(n_steps), options, reference=True))
            if len(cells) > MAX_CELLS:
                raise fail(
                    None,
                    f"the sweep expands to more than {MAX_CELLS} cells; is a range or list much longer than meant?",
                )
    return Sweep(
        name=name,
        cells=tuple(cells.values()),
        record=record,
        out=Path(out) if out else None,
        source=source,
        spec=data,
    )


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _boolean(value: Any, key: str, fail) -> bool:
    if not isinstance(value, bool):
        raise fail(key, f"expected true or false, got {value!r}")
    return value


def _values(value: Any, key: str, fail, *, scalar: bool = True) -> list[Any]:
    """The values a setting takes: a list as it is, a range table expanded, any other value alone."""
    if isinstance(value, list):
        if not value:
            raise fail(key, "empty list: give at least one value")
        values = value
    elif isinstance(value, dict):
        values = _range(value, key, fail)
    elif scalar:
        values = [value]
    else:
        raise fail(key, f"expected a list or a range {{start, stop, step}}, got {value!r}")
    seen = set()
    for v in values:
        try:
            text = _canonical(v)
        except (TypeError, ValueError):
            raise fail(
                key,
                f"unsupported value {v!r}: expected numbers, strings, booleans or lists of them",
            ) from None
        if text in seen:
            raise fail(key, f"the value {v!r} appears twice")
        seen.add(text)
    return values


def _range(table: dict[str, Any], key: str, fail) -> list[Any]:
    """Expand ``{start, stop, step}`` or ``{start, stop, num[, log]}`` (see the module docstring)."""
    shape = "a range is {start, stop, step} or {start, stop, num[, log]}"
    for k in table:
        if k not in RANGE_KEYS:
            raise fail(f"{key}.{k}", f"unknown range key; {shape}")
    for k in ("start", "stop"):
        if k not in table:
            raise fail(key, f"range without '{k}'; {shape}")
        if not _is_number(table[k]) or not math.isfinite(table[k]):
            raise fail(f"{key}.{k}", f"expected a finite number, got {table[k]!r}")
    start, stop = table["start"], table["stop"]
    integers = _is_int(start) and _is_int(stop)
    if "step" in table and "num" in table or not ("step" in table or "num" in table or integers):
        raise fail(
            key,
            f"a range needs one of 'step' and 'num' ('step' is 1 by default between integers); {shape}",
        )
    if "num" not in table:
        step = table.get("step", 1)
        if "log" in table:
            raise fail(f"{key}.log", "'log' goes with 'num', not with 'step'")
        if not _is_number(step) or not math.isfinite(step) or step == 0:
            raise fail(f"{key}.step", f"expected a non-zero number, got {step!r}")
        count = math.ceil((stop - start) / step - 1e-9)
        if count <= 0:
            raise fail(key, f"the range from {start} to {stop} (excluded) by {step} is empty")
        if integers and _is_int(step):
            return list(range(start, stop, step))
        values = [start + i * step for i in range(count)]
    else:
        num, log = table["num"], table.get("log", False)
        if not _is_int(num) or num < 2:
            raise fail(
                f"{key}.num",
                f"expected an integer >= 2 (a single value needs no range), got {num!r}",
            )
        if not isinstance(log, bool):
            raise fail(f"{key}.log", f"expected true or false, got {log!r}")
        if log and (start <= 0 or stop <= 0):
            raise fail(key, f"a log range needs start and stop > 0, got {start} and {stop}")
        if start == stop:
            raise fail(key, f"start and stop are both {start}: the range would repeat one value")
        values = list(np.geomspace(start, stop, num) if log else np.linspace(start, stop, num))
        if integers and all(abs(v - round(v)) < 1e-9 * max(1.0, abs(v)) for v in values):
            return [int(round(v)) for v in values]
    return [float(f"{v:.12g}") for v in values]


def _config_axes(table: dict[str, Any], fail) -> list[tuple[str, list[Any]]]:
    from becca import Config

    names = [f.name for f in dataclasses.fields(Config)]
    axes = []
    for name, value in table.items():
        key = f"config.{name}"
        if name not in names:
            raise fail(
                key, f"unknown Config field; the fields of becca.Config are: {', '.join(names)}"
            )
        values = _values(value, key, fail)
        for v in values:
            try:
                Config.from_dict({name: v})
            except (ValueError, TypeError) as error:
                raise fail(key, str(error)) from None
        axes.append((name, values))
    for combo in _product(axes):
        try:
            Config.from_dict(combo)
        except (ValueError, TypeError) as error:
            raise fail(
                "config", f"the combination {combo} is not a valid Config: {error}"
            ) from None
    return axes


def _world_axes(value: Any, fail) -> list[tuple[str, list[tuple[str, list[Any]]]]]:
    entries = [value] if isinstance(value, (str, dict)) else value
    if not isinstance(entries, list) or not entries:
        raise fail(
            "worlds",
            f"expected a non-empty list of world names or [[worlds]] tables, got {value!r}",
        )
    axes = []
    for i, entry in enumerate(entries):
        key = f"worlds[{i}]"
        if isinstance(entry, str):
            entry = {"name": entry}
        if not isinstance(entry, dict):
            raise fail(
                key, f"expected a world name or a table with 'name' and 'options', got {entry!r}"
            )
        for k in entry:
            if k not in WORLD_KEYS:
                raise fail(f"{key}.{k}", f"unknown key; a world has: {', '.join(WORLD_KEYS)}")
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            raise fail(f"{key}.name", f"expected a world name (see 'becca worlds'), got {name!r}")
        options = entry.get("options", {})
        if not isinstance(options, dict):
            raise fail(f"{key}.options", f"expected a table of world options, got {options!r}")
        axes.append(
            (
                name,
                [
                    (option, _values(v, f"{key}.options.{option}", fail))
                    for option, v in options.items()
                ],
            )
        )
    return axes


def _product(axes: Sequence[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    names = [name for name, _ in axes]
    return [dict(zip(names, combo)) for combo in itertools.product(*(values for _, values in axes))]


def _check_world(name: str, options: dict[str, Any], index: int, has_options: bool, fail) -> bool:
    """Build the world once to check its name and options; return whether it has an expert."""
    import worlds

    if ":" not in name and name not in worlds.available():
        raise fail(
            f"worlds[{index}].name",
            f"unknown world {name!r}; available worlds: {', '.join(worlds.available())}",
        )
    try:
        world = worlds.make(name, **options)
    except Exception as error:
        key = f"worlds[{index}]" + (".options" if has_options else ".name")
        for option, value in options.items():  # name the option at fault when one alone fails
            try:
                worlds.make(name, **{option: value}).close()
            except Exception:
                key = f"worlds[{index}].options.{option}"
                break
        raise fail(key, f"cannot build world {name!r} with options {options}: {error}") from None
    try:
        return bool(world.has_expert)
    finally:
        world.close()


# The table -----------------------------------------------------------------------------------


def _cell_row(
    cell: Cell, result: dict[str, Any], *, log: str | None, revision: str | None
) -> dict[str, Any]:
    """The table row of ``cell`` from :func:`testbed.bench.run_cell`'s result (or a failed cell's)."""
    failed = bool(result.get("error"))
    row: dict[str, Any] = {
        "key": cell.key, "world": cell.world, "agent": cell.agent, "seed": cell.seed, "steps": cell.steps,
        "reference": cell.reference, "options": dict(cell.options), "config": cell.config, "stats": result.get("stats") or {},
        "log": None if failed else log, "error": result.get("error") or None, "revision": revision,
        "finished": datetime.datetime.now().isoformat(timespec="seconds"),
    }  # fmt: skip
    for name in FLOAT_COLUMNS:
        row[name] = math.nan if failed else float(result.get(name, math.nan))
    if not failed:
        row["final"] = _final(result["curve"], result["curve_steps"])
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
        if self.file is not None:
            self.file.close()
        temporary = self.path.with_name(self.path.name + ".tmp")
        with open(temporary, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(self.columns)
            f.writelines(_csv_line(row, self.columns) for row in rows)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temporary, self.path)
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


# Running -------------------------------------------------------------------------------------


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
        from tqdm import tqdm

        bar = tqdm(
            total=len(todo),
            desc=f"sweep {sweep.name}",
            unit="cell",
            dynamic_ncols=True,
            file=sys.stderr,
        )
        if skipped:
            bar.write(
                f"sweep: {skipped} of {len(sweep.cells)} cells already done in {table_path}",
                file=sys.stderr,
            )

    def on_result(index: int, result: dict[str, Any]) -> None:
        if result.get("interrupted"):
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
            _, interrupted = bench.run_cells(specs, jobs=jobs, on_result=on_result)
        else:
            interrupted = _run_ray(specs, on_result, address=address, jobs=jobs)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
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
    temporary = result.out / (META + ".tmp")
    temporary.write_text(json.dumps(meta, indent=1, default=str) + "\n")
    os.replace(temporary, result.out / META)


def _ray_cell(spec: dict[str, Any]) -> dict[str, Any]:
    """A Ray task: one cell, with its failure turned into a failed cell as on the local pool."""
    try:
        return bench.run_cell(**spec)
    except Exception as error:
        return bench._failed_cell(spec, error)


def _run_ray(
    specs: list[dict[str, Any]],
    on_result: Callable[[int, dict[str, Any]], None],
    *,
    address: str | None,
    jobs: int | None,
) -> bool:
    """Run ``specs`` as Ray tasks; call ``on_result`` as each ends; return whether Ctrl-C stopped them."""
    try:
        import ray
    except ImportError:
        raise ImportError("the ray backend needs Ray: .venv/bin/pip install -e '.[ray]'") from None

    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"runtime_env": {"env_vars": dict(bench._SINGLE_THREADED)}}
        if address is not None:
            options["address"] = address
        elif not os.environ.get("RAY_ADDRESS"):
            options |= {"num_cpus": jobs or os.cpu_count(), "include_dashboard": False}
        ray.init(**options)
    task = ray.remote(num_cpus=1, max_retries=1)(_ray_cell)
    refs = {task.remote(spec): i for i, spec in enumerate(specs)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                i = refs[ref]
                try:
                    cell = ray.get(ref)
                except Exception as error:  # the worker died, or the task could not run there
                    cell = bench._failed_cell(specs[i], getattr(error, "cause", None) or error)
                if cell.get("error"):
                    print(
                        f"sweep: {cell['world']}/{cell['agent']} seed {cell['seed']} failed: {cell['error']}",
                        file=sys.stderr,
                    )
                on_result(i, cell)
        return False
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref)
        return True
    finally:
        if started_here:
            ray.shutdown()


# Summaries -----------------------------------------------------------------------------------


def _settings_text(row: dict[str, Any]) -> str:
    items = [f"{k}={_text(v)}" for k, v in {**row["options"], **(row["config"] or {})}.items()]
    return ", ".join(items) or "(defaults)"


def summary_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per combination of settings other than the seed (reference runs left out), in order.

    Each has world, agent, steps, settings (options and config overrides as text), runs
    (that finished), failed, last_half_mean/last_half_std and normalized/normalized_std
    (mean and sample std over seeds) and ms_per_step (median over runs).
    """
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        if not row["reference"]:
            groups.setdefault(
                _canonical(
                    [row["world"], row["agent"], row["steps"], row["options"], row["config"]]
                ),
                [],
            ).append(row)
    summary = []
    for members in groups.values():
        good = [r for r in members if not r["error"]]
        first = members[0]
        summary.append(
            {
                "world": first["world"], "agent": first["agent"], "steps": first["steps"], "settings": _settings_text(first),
                "runs": len(good), "failed": len(members) - len(good),
                "last_half_mean": bench._nanmean([r["last_half_mean"] for r in good]), "last_half_std": bench._std([r["last_half_mean"] for r in good]),
                "normalized": bench._nanmean([r["normalized"] for r in good]), "normalized_std": bench._std([r["normalized"] for r in good]),
                "ms_per_step": float(np.median([r["ms_per_step"] for r in good])) if good else math.nan,
            }
        )  # fmt: skip
    return summary


def summary_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of :func:`summary_rows`, with a note saying what the columns are."""
    lines = [
        "| world | agent | steps | settings | runs | last-half reward | normalized | ms/step |",
        "|---|---|---:|---|---:|---:|---:|---:|",
    ]
    for s in summary_rows(rows):
        runs = str(s["runs"]) + (f" ({s['failed']} failed)" if s["failed"] else "")
        ms = "—" if math.isnan(s["ms_per_step"]) else f"{s['ms_per_step']:.3f}"
        cols = [
            s["world"],
            s["agent"],
            str(s["steps"]),
            s["settings"],
            runs,
            bench._pm(s["last_half_mean"], s["last_half_std"], "+.3f"),
            bench._pm(s["normalized"], s["normalized_std"], ".2f"),
            ms,
        ]
        lines.append("| " + " | ".join(cols) + " |")
    lines += [
        "",
        "- *last-half reward*: mean reward per step over the second half of a run; *normalized*: (run − random) / (expert − random) against the "
        "random and expert runs of the same world, options, steps and seed. Both: mean ± sample std over seeds.",
    ]
    errors = [
        f"{r['world']}/{r['agent']} seed {r['seed']} ({_settings_text(r)}): {r['error']}"
        for r in rows
        if r["error"]
    ]
    if errors:
        lines += ["", "Failed runs:", *[f"- {e}" for e in errors]]
    return "\n".join(lines)


def swept_settings(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The settings that take more than one value among the non-reference rows: ``steps``,
    ``opt.NAME`` (world options) and ``cfg.NAME`` (config overrides), in order of appearance."""
    values: dict[str, set[str]] = {}
    for row in rows:
        if row["reference"]:
            continue
        values.setdefault("steps", set()).add(_canonical(row["steps"]))
        for prefix, table in (("opt.", row["options"]), ("cfg.", row["config"] or {})):
            for k, v in table.items():
                values.setdefault(prefix + k, set()).add(_canonical(v))
    return [name for name, seen in values.items() if len(seen) > 1]


def _setting(row: dict[str, Any], name: str) -> Any:
    if name in ("steps", "agent"):
        return row[name]
    prefix, key = name[:4], name[4:]
    table = row["options"] if prefix == "opt." else (row["config"] or {})
    return table.get(key, _MISSING)


_MISSING = object()


def plot_summary(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike, *, title: str | None = None
) -> Path:
    """Write a PNG: one panel per swept setting, the score against the setting's values.

    One line per world and agent. Each point is the mean over seeds of the seed's mean
    score over the other settings' values; the bar is ± the sample std over seeds and the
    dots are the seeds. The score is the normalized score, or the last-half reward in a
    panel where no normalized score exists (a world without an expert). With nothing
    swept but worlds and agents, one panel shows the score of each agent.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good = [r for r in rows if not r["reference"] and not r["error"]]
    settings = swept_settings(good) or ["agent"]
    ncols = min(3, len(settings))
    nrows = math.ceil(len(settings) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.5 * ncols, 3.4 * nrows), squeeze=False)
    for ax, name in zip(axes.flat, settings):
        members = [r for r in good if _setting(r, name) is not _MISSING]
        metric = (
            "normalized"
            if any(math.isfinite(r["normalized"]) for r in members)
            else "last_half_mean"
        )
        xs = sorted(
            {_canonical(_setting(r, name)) for r in members},
            key=lambda t: (
                not _is_number(json.loads(t)),
                json.loads(t) if _is_number(json.loads(t)) else t,
            ),
        )
        numeric = all(_is_number(json.loads(x)) for x in xs)
        positions = {x: (json.loads(x) if numeric else i) for i, x in enumerate(xs)}
        line_of = (
            (lambda r: r["world"]) if name == "agent" else (lambda r: f"{r['world']}, {r['agent']}")
        )
        lines = list(dict.fromkeys(line_of(r) for r in members))
        for n, label in enumerate(lines):
            ours = [r for r in members if line_of(r) == label]
            points = []
            for x in xs:
                per_seed: dict[int, list[float]] = {}
                for r in ours:
                    if _canonical(_setting(r, name)) == x and math.isfinite(r[metric]):
                        per_seed.setdefault(r["seed"], []).append(r[metric])
                seed_means = [float(np.mean(v)) for v in per_seed.values()]
                if seed_means:
                    points.append((positions[x], seed_means))
            if not points:
                continue
            color = f"C{n % 10}"
            # categories: no line between them, and lines side by side so their bars do not overlap
            shift = 0.0 if numeric else 0.1 * (n - (len(lines) - 1) / 2)
            px = np.array([p for p, _ in points], dtype=float) + shift
            mean = np.array([np.mean(s) for _, s in points])
            std = np.array([np.std(s, ddof=1) if len(s) > 1 else 0.0 for _, s in points])
            ax.errorbar(
                px,
                mean,
                yerr=std,
                color=color,
                marker="o",
                ms=4,
                capsize=3,
                lw=1.5,
                ls="-" if numeric else "none",
                label=label,
            )
            for p, s in points:
                ax.scatter(np.full(len(s), p + shift), s, color=color, s=14, alpha=0.4, lw=0)
        if (
            numeric
            and len(xs) > 2
            and min(positions.values()) > 0
            and max(positions.values()) / min(positions.values()) >= 100
        ):
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(
                range(len(xs)),
                [_text(json.loads(x)) for x in xs],
                rotation=30 if len(xs) > 4 else 0,
            )
            ax.set_xlim(-0.5, len(xs) - 0.5)
        if metric == "normalized":
            for level in (0.0, 1.0):
                ax.axhline(level, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel(
            {"steps": "steps per run", "agent": "agent"}.get(
                name, name.replace("opt.", "world option ").replace("cfg.", "config ")
            )
        )
        ax.set_ylabel("normalized score" if metric == "normalized" else "last-half reward")
        ax.grid(alpha=0.3)
        if lines:
            ax.legend(fontsize="small")
    for ax in list(axes.flat)[len(settings) :]:
        ax.axis("off")
    seeds = len({r["seed"] for r in good})
    caption = f"mean over {seeds} seed(s), bars ± std over seeds, dots: seeds"
    fig.suptitle(f"{title}\n{caption}" if title else caption, fontsize="medium")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
