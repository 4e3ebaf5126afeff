"""Saving and loading agents: writing an agent file, and reading one with every check.

An agent file is a zip of .npy members (numpy's ``.npz``; never pickle): ``meta`` (JSON text:
format, version, sizes, seed, steps, config, the generator's state, the world it ran in),
the state arrays (:mod:`becca.agent_file` declares each), and optionally ``world.*`` (the
world's snapshot). :func:`save` writes one atomically (:func:`becca.files.atomic_write`).
:func:`load` reads the zip directory and each member's .npy header first and checks them
against the metadata, so a file cannot make the loader allocate more than the agent it
describes needs (capped by :data:`LIMITS` and :data:`MAX_STATE_BYTES`, 1 GiB), then checks
every value (finite, indices in range). Loading peaks at that state's size and a few MiB: the
largest member, the coactivity, is read straight into the new agent's array (:data:`_IN_PLACE`).
Files of older versions upgrade in one place: their configs in :mod:`becca.upgrade`, their
arrays by :data:`becca.agent_file.SINCE`.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any, Self, TypeVar

import numpy as np

from . import agent_file, upgrade
from .config import Config
from .files import atomic_write, open_regular

A = TypeVar("A")  # becca.Agent (not imported here: the agent imports this module)

LIMITS = agent_file.LIMITS
MAX_STATE_BYTES = agent_file.MAX_STATE_BYTES
FORMAT = "becca-agent"
FORMAT_VERSION = 20
_VERSIONS = list(range(1, FORMAT_VERSION + 1))


def save(
    agent: Any, path: str | os.PathLike, world_state: dict[str, np.ndarray] | None = None
) -> None:
    """Write ``agent`` to ``path`` atomically (see :meth:`becca.Agent.save`)."""
    meta = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "n_observations": agent.n_observations,
        "n_actions": agent.n_actions,
        "seed": agent.seed,
        "steps": agent.steps,
        "config": agent.config.to_dict(),
        "rng": agent.rng.bit_generator.state,
        "world": agent.trained_in,
    }
    arrays: dict[str, np.ndarray] = {"meta": np.array(json.dumps(meta)), "action": agent.action}
    arrays.update({f"fc.{k}": v for k, v in agent.feature_creator.state_arrays().items()})
    arrays.update({f"rl.{k}": v for k, v in agent.learner.state_arrays().items()})
    for key, value in (world_state or {}).items():
        arrays[f"world.{key}"] = np.asarray(value)
    with atomic_write(path, "agent file") as f:
        np.savez_compressed(f, **arrays)


def load(cls: type[A], path: str | os.PathLike) -> A:
    """Read an agent file into a new ``cls`` (see :meth:`becca.Agent.load`)."""
    path = Path(path)
    with _Archive(path) as archive:
        meta = archive.meta()
        config, n_observations, n_actions = _checked_meta(path, meta)
        arrays = archive.state(config, n_observations, n_actions, meta["steps"], meta["version"])
        world_state = archive.world_state()
        try:
            agent = cls(n_observations, n_actions, config=config, seed=meta["seed"])
            agent.rng.bit_generator.state = meta["rng"]
            agent.steps = int(meta["steps"])
            agent.action = np.array(arrays["action"], dtype=np.float64)
            agent.feature_creator.load_arrays(
                {k[3:]: v for k, v in arrays.items() if k.startswith("fc.")}
            )
            agent.learner.load_arrays({k[3:]: v for k, v in arrays.items() if k.startswith("rl.")})
        except (KeyError, ValueError, TypeError) as error:
            raise ValueError(
                f"{path}: BECCA agent file is inconsistent or incomplete: {error}"
            ) from None
        for name, place in _IN_PLACE.items():  # read last, straight into the agent's array
            rows, columns = arrays[name].shape
            archive.read_into(name, place(agent)[:rows, :columns])
    agent.trained_in = meta.get("world")
    agent.world_state = world_state
    return agent


# Members read straight into the loaded agent's own array (a block of it) once the rest is in,
# not into memory of their own first: the coactivity, n x n, is most of a large agent's state,
# so that loading takes little more memory than the agent (a stand-in of zeros, which takes
# none, goes to load_arrays in its place).
_IN_PLACE = {"fc.coactivity": lambda agent: agent.feature_creator.coactivity}
_READ_BYTES = 2**20  # what read_into reads at a time


def _checked_meta(path: Path, meta: dict[str, Any]) -> tuple[Config, int, int]:
    """The config and sizes of the metadata, each checked against :data:`becca.agent_file.LIMITS`."""

    def bad(field: str, problem: str) -> ValueError:
        return ValueError(f"{path}: agent file field {field!r} {problem}")

    version = meta.get("version")
    if version not in _VERSIONS:
        raise ValueError(
            f"{path}: BECCA agent file version {version!r}, this code reads versions {_VERSIONS}"
        )
    sizes = {}
    for field in ("n_observations", "n_actions", "steps"):
        value = meta.get(field)
        if isinstance(value, bool) or not isinstance(value, int) or value < (field != "steps"):
            raise bad(
                field,
                f"is {value!r}, expected a {'non-negative' if field == 'steps' else 'positive'} integer",
            )
        if value > agent_file.LIMITS.get(field, 2**62):
            raise bad(field, f"is {value}, more than the format's limit {agent_file.LIMITS[field]}")
        sizes[field] = value
    if not isinstance(meta.get("config"), dict):
        raise bad("config", "is missing or not a table of settings")
    for field, limit in agent_file.LIMITS.items():
        value = meta["config"].get(field)
        if isinstance(value, int) and not isinstance(value, bool) and value > limit:
            raise bad(f"config.{field}", f"is {value}, more than the format's limit {limit}")
    values = meta["config"]
    if version < FORMAT_VERSION:
        values = upgrade.config(version, values, bad)
    try:
        config = Config.from_dict(values)
    except (TypeError, ValueError) as error:
        raise bad("config", f"is not a valid config: {error}") from None
    need = agent_file.state_bytes(sizes["n_observations"], sizes["n_actions"], config)
    if need > agent_file.MAX_STATE_BYTES:
        raise bad(
            "config.max_features",
            f"makes an agent of {need / 2**20:.0f} MiB with {sizes['n_observations']} observations, "
            f"more than the format's limit of {agent_file.MAX_STATE_BYTES / 2**20:.0f} MiB",
        )
    seed = meta.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise bad("seed", f"is {seed!r}, expected a non-negative integer or null")
    world = meta.get("world")
    if world is not None and not (isinstance(world, dict) and isinstance(world.get("name"), str)):
        raise bad("world", f"is {world!r}, expected a table with the world's name and sizes")
    return config, sizes["n_observations"], sizes["n_actions"]


class _Archive:
    """An agent file opened for checked reading: members are read only after their size is known."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.file = open_regular(path, "agent file")
        try:
            self.zip = zipfile.ZipFile(self.file)
        except (zipfile.BadZipFile, OSError, EOFError, ValueError) as error:
            self.file.close()
            raise ValueError(
                f"{path}: not a BECCA agent file (expected an .npz archive, a zip of arrays; "
                f"{'truncated or corrupt' if zipfile.is_zipfile(path) else 'this is not one'}: {error})"
            ) from None
        infos = self.zip.infolist()
        if len(infos) > agent_file.MAX_MEMBERS:
            raise self.bad(
                "archive", f"has {len(infos)} members, more than {agent_file.MAX_MEMBERS}"
            )
        self.members = {}
        for info in infos:
            if not info.filename.endswith(".npy"):
                raise self.bad(info.filename, "is not an .npy array")
            self.members[info.filename[:-4]] = info

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.zip.close()
        self.file.close()

    def bad(self, field: str, problem: str) -> ValueError:
        return ValueError(f"{self.path}: agent file field {field!r} {problem}")

    def header(self, name: str) -> tuple[tuple[int, ...], np.dtype, bool]:
        """The shape, dtype and order member ``name`` declares, read without reading its data."""
        if name not in self.members:
            raise self.bad(name, "is missing (truncated or not a BECCA agent file?)")
        try:
            with self.zip.open(self.members[name]) as f:
                version = np.lib.format.read_magic(f)
                read = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, fortran, dtype = read(f)
                offset = f.tell()
        except (
            ValueError,
            OSError,
            EOFError,
            zipfile.BadZipFile,
            RuntimeError,
            zlib.error,
        ) as error:
            raise self.bad(name, f"has no valid .npy header ({error})") from None
        if dtype.hasobject:
            raise self.bad(name, "holds Python objects (pickle), which this format never loads")
        if any(n < 0 for n in shape):
            raise self.bad(name, f"declares the shape {shape}, expected no negative dimension")
        declared = self.members[name].file_size
        if declared != offset + dtype.itemsize * math.prod(shape):
            raise self.bad(
                name,
                f"declares {declared} bytes in the archive, its header {shape} {dtype} needs "
                f"{offset + dtype.itemsize * math.prod(shape)}",
            )
        return shape, dtype, fortran

    def array(self, name: str, limit: int) -> np.ndarray:
        """Member ``name`` read whole, after checking its declared size is at most ``limit`` bytes."""
        shape, dtype, fortran = self.header(name)
        nbytes = dtype.itemsize * math.prod(shape)
        if nbytes > limit:
            raise self.bad(name, f"declares {nbytes} bytes, more than {limit} for it")
        try:
            with self.zip.open(self.members[name]) as f:
                np.lib.format.read_magic(f)
                f.read(self.members[name].file_size - nbytes - f.tell())
                data = f.read(nbytes)
        except (OSError, EOFError, zipfile.BadZipFile, ValueError, zlib.error) as error:
            raise self.bad(name, f"cannot be read (truncated or corrupt: {error})") from None
        if len(data) != nbytes:
            raise self.bad(name, f"is truncated: {len(data)} of {nbytes} bytes")
        return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")

    def read_into(self, name: str, target: np.ndarray) -> None:
        """Read the 2-D float member ``name`` into ``target`` (of its shape) a row at a time,
        checking each row is finite: the member takes no memory of its own."""
        shape, dtype, fortran = self.header(name)
        rows = target.T if fortran else target
        row_bytes = dtype.itemsize * rows.shape[1]
        info = self.members[name]
        try:
            with self.zip.open(info) as f:
                np.lib.format.read_magic(f)
                f.read(info.file_size - row_bytes * rows.shape[0] - f.tell())
                step = max(1, _READ_BYTES // max(row_bytes, 1))  # rows a read
                for i in range(0, rows.shape[0], step):
                    count = min(step, rows.shape[0] - i)
                    data = f.read(row_bytes * count)
                    if len(data) != row_bytes * count:
                        raise self.bad(name, f"is truncated at row {i} of {rows.shape[0]}")
                    values = np.frombuffer(data, dtype=dtype)
                    if not np.isfinite(values).all():
                        j = int(np.flatnonzero(~np.isfinite(values))[0])
                        raise self.bad(
                            name,
                            f"has a non-finite value ({values[j]}) at flat index "
                            f"{i * rows.shape[1] + j}",
                        )
                    rows[i : i + count] = values.reshape(count, rows.shape[1])
        except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as error:
            raise self.bad(name, f"cannot be read (truncated or corrupt: {error})") from None

    def meta(self) -> dict[str, Any]:
        if "meta" not in self.members:
            raise ValueError(f"{self.path}: not a BECCA agent file (no metadata)")
        text = self.array("meta", agent_file.MAX_META_BYTES)
        try:
            meta = json.loads(str(text))
        except (json.JSONDecodeError, TypeError, ValueError) as error:
            raise ValueError(
                f"{self.path}: not a BECCA agent file (no valid metadata: {error})"
            ) from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            found = meta.get("format") if isinstance(meta, dict) else None
            raise ValueError(f"{self.path}: not a BECCA agent file (format {found!r})")
        return meta

    def state(
        self, config: Config, n_observations: int, n_actions: int, steps: int, version: int
    ) -> dict[str, np.ndarray]:
        """The state arrays of a file of ``version``, each checked against :data:`becca.agent_file.ARRAYS`
        before and after reading."""
        general = config.learner == "general"
        table = {
            name: spec
            for name, spec in agent_file.ARRAYS.items()
            if agent_file.SINCE.get(name, 1) <= version
            and (general or version < 20 or name not in agent_file.GENERAL_ONLY_ARRAYS)
        }
        z = agent_file.parts(n_observations, n_actions, config)
        z.update(o=n_observations, a=n_actions, s=n_observations + n_actions, steps=steps)
        z.update(L=z["q"] + config.max_features)
        z["a+1"] = n_actions + 1
        headers = {name: self.header(name) for name in table}
        for size, (name, bounds) in agent_file.FREE_SIZES.items():
            shape = headers[name][0]
            value = shape[0] if shape else -1
            low, high = bounds(z, config)
            if not low <= value <= high:
                raise self.bad(name, f"has length {value}, expected {low} to {high}")
            z[size] = value
            z.update(n=z["s"] + z.get("f", 0), l=z["q"] + z.get("f", 0))
        expected = {
            name: tuple(d if isinstance(d, int) else z[d] for d in dims)
            for name, (_, dims, _) in table.items()
        }
        total = sum(headers[n][1].itemsize * math.prod(shape) for n, shape in expected.items())
        if total > agent_file.MAX_STATE_BYTES:
            largest = max(expected, key=lambda n: math.prod(expected[n]))
            raise self.bad(
                largest,
                f"makes the state {total / 2**20:.0f} MiB, more than the format's limit of "
                f"{agent_file.MAX_STATE_BYTES / 2**20:.0f} MiB",
            )
        arrays = {}
        for name, (kind, _, values) in table.items():
            shape, dtype, _ = headers[name]
            if dtype.kind not in ({"f"} if kind == "f" else {"i", "u"}) or shape != expected[name]:
                raise self.bad(
                    name,
                    f"is {dtype} of shape {shape}, expected "
                    f"{'floats' if kind == 'f' else 'integers'} of shape {expected[name]}",
                )
            if name in _IN_PLACE:  # read by read_into, after the agent is made
                arrays[name] = np.broadcast_to(np.zeros((), dtype), shape)
                continue
            array = self.array(name, dtype.itemsize * math.prod(shape))
            if kind == "f":
                self.check_finite(name, array)
            if values is not None and array.size:
                self.check_range(name, array.ravel(), values(z))
            arrays[name] = array
        grouped = arrays["fc.input_group"]
        counts = np.bincount(grouped[grouped >= 0], minlength=z["g"])
        if not np.array_equal(counts, arrays["fc.group_sizes"]):
            raise self.bad(
                "fc.group_sizes",
                f"is {arrays['fc.group_sizes'].tolist()}, the inputs' groups count {counts.tolist()}",
            )
        return arrays

    def check_finite(self, name: str, array: np.ndarray) -> None:
        """``ValueError`` at the first NaN or infinity of the float array ``array``."""
        if not np.isfinite(array).all():
            i = int(np.flatnonzero(~np.isfinite(array.ravel()))[0])
            raise self.bad(name, f"has a non-finite value ({array.ravel()[i]}) at flat index {i}")

    def check_range(self, name: str, flat: np.ndarray, ranges) -> None:
        """``ValueError`` at the first value outside its range (one range for all, or one per element)."""
        low, high = np.array(ranges if isinstance(ranges, list) else [ranges], dtype=float).T
        bad = np.flatnonzero((flat < low) | (flat > high))
        if bad.size:
            i = int(bad[0])
            lo, hi = (low[i], high[i]) if low.size > 1 else (low[0], high[0])
            raise self.bad(name, f"has {flat[i]} at index {i}, expected {lo:g} to {hi:g}")

    def world_state(self) -> dict[str, np.ndarray] | None:
        """The saved world snapshot (``world.*`` members), or None; at most :data:`becca.agent_file.MAX_WORLD_BYTES`."""
        names = [name for name in self.members if name.startswith("world.")]
        left, state = agent_file.MAX_WORLD_BYTES, {}
        for name in names:
            array = self.array(name, left)
            if array.dtype.kind not in "biufU":
                raise self.bad(name, f"is {array.dtype}, expected numbers or text")
            if array.dtype.kind == "f":  # what the world restores must be as sound as the agent
                self.check_finite(name, array)
            left -= array.nbytes
            state[name[len("world.") :]] = array
        unknown = (
            set(self.members)
            - set(agent_file.ARRAYS)
            - agent_file.RETIRED_ARRAYS
            - set(names)
            - {"meta"}
        )
        if unknown:
            raise self.bad(min(unknown), "is not part of a BECCA agent file")
        return state or None
