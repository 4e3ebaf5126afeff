"""Sweep files: parsing and validating a sweep's TOML into its cells (:class:`Sweep`, :class:`Cell`)."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from becca.files import open_regular

from ..cell import check_steps

TOP_KEYS = ("name", "steps", "seeds", "agents", "worlds", "config", "record", "reference", "out")
WORLD_KEYS = ("name", "options")
RANGE_KEYS = ("start", "stop", "step", "num", "log")
MAX_CELLS = 100_000


class SweepFileError(ValueError):
    """A sweep file that cannot be run: names the file and the key that is wrong."""

    def __init__(self, source: str, key: str | None, message: str) -> None:
        self.source, self.key = source, key
        super().__init__(f"sweep file {source}: " + (f"key {key!r}: " if key else "") + message)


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
        file = open_regular(path, "sweep file")
    except FileNotFoundError:
        raise SweepFileError(str(path), None, "no such file") from None
    except ValueError as error:  # not a regular file (a directory, a FIFO, a device)
        raise SweepFileError(str(path), None, str(error).split(": ", 1)[1]) from None
    try:
        with file:
            data = tomllib.loads(file.read().decode())
    except tomllib.TOMLDecodeError as error:
        raise SweepFileError(str(path), None, f"not valid TOML: {error}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SweepFileError(str(path), None, f"cannot read it ({error})") from None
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
        _check_count(seeds_value, "seeds", fail)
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

    # Counted before anything is expanded: the settings' product can be vast.
    config_count = math.prod(len(values) for _, values in config_axes)
    per_world = len(steps) * len(seeds) * (len(agents) + 2 * reference)
    per_world += len(steps) * len(seeds) * (config_count - 1) * ("becca" in agents)
    _check_count(
        sum(math.prod(len(v) for _, v in option_axes) for _, option_axes in world_axes) * per_world,
        None,
        fail,
    )
    cells: dict[str, Cell] = {}

    def add(cell: Cell) -> None:
        cells.setdefault(cell.key, cell)

    config_combos = _product(config_axes)
    for i, (world, option_axes) in enumerate(world_axes):
        for options in _product(option_axes):
            has_expert, n_actions = (
                _check_world(world, options, i, bool(option_axes), fail)
                if check_worlds
                else (True, 1)
            )
            try:
                check_steps(max(steps), n_actions)
            except ValueError as error:
                raise fail("steps", f"{max(steps)} steps of {world!r}: {error}") from None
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
        _check_count(count, key, fail)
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
        _check_count(num, key, fail)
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
    _check_count(math.prod(len(values) for _, values in axes), "config", fail)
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


def _check_count(count: int, key: str | None, fail) -> None:
    """Refuse, before expanding it, a setting or a sweep of more than :data:`MAX_CELLS` cells."""
    if count > MAX_CELLS:
        raise fail(
            key,
            f"expands to {count} cells or values, more than the limit of {MAX_CELLS}; "
            "is a range or list much longer than meant?",
        )


def _product(axes: Sequence[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    names = [name for name, _ in axes]
    return [dict(zip(names, combo)) for combo in itertools.product(*(values for _, values in axes))]


def _check_world(
    name: str, options: dict[str, Any], index: int, has_options: bool, fail
) -> tuple[bool, int]:
    """Build the world once to check its name and options; return whether it has an expert and
    its number of actions."""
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
        return bool(world.has_expert), int(world.n_actions)
    finally:
        world.close()
