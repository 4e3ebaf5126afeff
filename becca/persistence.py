"""Saving and loading agents: the agent file format, its checks and its older versions.

An agent file is a zip of .npy members (numpy's ``.npz``; never pickle): ``meta`` (JSON text:
format, version, sizes, seed, steps, config, the generator's state, the world it ran in),
the state arrays of :data:`_ARRAYS`, and optionally ``world.*`` (the world's snapshot).
:func:`save` writes one atomically (:func:`becca.files.atomic_write`). :func:`load` reads the
zip directory and each member's .npy header first and checks them against the metadata, so a
file cannot make the loader allocate more than the agent it describes needs (capped by
:data:`LIMITS` and :data:`MAX_STATE_BYTES`, 1 GiB), then checks every value (finite, indices in
range). Loading peaks at that state's size and a few MiB: the largest member, the coactivity,
is read straight into the new agent's array (:data:`_IN_PLACE`).
Files of older versions upgrade in one place: their configs in :mod:`becca.upgrade`, and here
the arrays each version first carried (:data:`_SINCE`) or no longer carries.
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

from . import upgrade
from .coarse_value import CoarseValue
from .config import Config
from .conjunctions import BUCKETS
from .files import atomic_write, open_regular

A = TypeVar("A")  # becca.Agent (not imported here: the agent imports this module)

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


# --- The file format ------------------------------------------------------------------------------
#
# An agent file is a zip of .npy members: ``meta`` (JSON text), the state arrays below, and
# optionally ``world.*`` (the world's snapshot). Loading reads the zip directory and each
# member's .npy header first and checks them against the metadata, so a file cannot make
# the loader allocate more than the agent it describes needs, and that is capped too.

LIMITS = {
    "n_observations": 100_000,
    "n_actions": 10_000,
    "max_features": 10_000,
    "max_pairs": 1_000_000,
    "max_groups": 10_000,
    "max_group_size": 100_000,
    "nucleation_interval": 100_000,
}
"""The largest sizes an agent file may declare (its metadata and config)."""
MAX_STATE_BYTES = 2**30
"""The most memory (bytes) the arrays of a loaded agent may take at their caps' size."""
_MAX_META_BYTES = 2**20
_MAX_MEMBERS = 1_000
_MAX_WORLD_BYTES = 2**26  # a world's snapshot: physics and generator state, small

# The sizes an agent's arrays are made of. Fixed by the metadata: o observations, a actions,
# s = o + a sensed, q primitive inputs of the learner (o or 0), L = q + max_features the
# learner's width. Read from the file, each from one array's length and bounded by the config:
_FREE_SIZES = {
    "f": ("fc.features", lambda z, c: (0, c.max_features)),  # features made
    "p": ("rl.count", lambda z, c: (0, c.max_pairs)),  # model pairs
    "k": ("fc.pending", lambda z, c: (0, c.nucleation_interval)),  # pending correlation rows
    "g": ("fc.group_sizes", lambda z, c: (0, c.max_groups)),  # groups
    "i": ("fc.input", lambda z, c: (z["s"], z["s"] + z["f"])),  # the last input's length
}
# Then n = s + f feature-creator inputs and l = q + f learner features in use.
#
# Every state array: its kind ("f" float, "i" integer), its shape in those sizes, and the
# range of its values (None: any finite value); a list gives one range per element.
# A new state array joins with one line.
_ARRAYS: dict[str, tuple[str, tuple, Any]] = {
    "action": ("f", ("a",), lambda z: (0, 1)),
    "fc.steps": ("i", (), lambda z: (z["steps"], z["steps"])),
    "fc.coactivity": ("f", ("n", "n"), None),
    "fc.scale": ("f", (), lambda z: (0, np.inf)),
    "fc.mean": ("f", ("n",), None),
    "fc.birth": ("i", ("n",), lambda z: (0, z["steps"])),
    "fc.pending": ("f", ("k", "n"), None),
    "fc.pending_weight": ("f", ("k",), None),
    "fc.input_group": ("i", ("n",), lambda z: (-1, z["g"] - 1)),
    "fc.group_sizes": ("i", ("g",), lambda z: (1, z["n"])),
    "fc.features": ("f", ("f", "n"), None),
    "fc.feature_group": ("i", ("f",), lambda z: (0, z["g"] - 1)),
    "fc.footprint": ("f", ("f", "s"), None),
    "fc.modified_activity": ("f", ("f",), None),
    "fc.activity": ("f", ("f",), None),
    "fc.input": ("f", ("i",), None),
    "rl.cause_action": ("i", ("p",), lambda z: (-1, z["a"] - 1)),
    "rl.cause_action_weight": ("f", ("p",), None),
    "rl.effect": ("i", ("p",), lambda z: (0, z["l"] - 1)),
    "rl.count": ("f", ("p",), lambda z: (0, np.inf)),
    "rl.value": ("f", ("p",), None),
    "rl.reward_effect": ("f", ("p",), None),  # the lookahead's (file version 11 on)
    "rl.cause_working_memory": ("f", ("p", "L"), None),
    "rl.working_memory": ("f", ("L",), None),
    "rl.reward_map": ("f", ("L",), None),
    "rl.previous_working_memory": ("f", ("L",), None),
    "rl.action_values": ("f", ("a+1",), None),
    "rl.one_time_reward": ("f", ("a+1",), None),  # the lookahead's (file version 11 on)
    # Relevance-weighted contexts (file version 3 on; see _SINCE)
    "rl.cause_norm": ("f", ("p",), lambda z: (0, np.inf)),
    "rl.cause_centre": ("f", ("p",), None),
    "rl.context_weights": ("f", ("L",), lambda z: (0, 1)),
    "rl.previous_features": ("f", ("L",), None),
    "rl.context_center": ("f", ("L",), None),
    "rl.relevance.count": ("f", ("a+1",), lambda z: (0, np.inf)),
    "rl.relevance.change_mean": ("f", ("a+1", "L"), None),
    "rl.relevance.change_all": ("f", ("L",), None),
    "rl.relevance.change_square": ("f", ("L",), None),
    "rl.relevance.mean": ("f", ("L",), None),
    "rl.relevance.square": ("f", ("L",), None),
    "rl.relevance.lag": ("f", ("L",), None),
    "rl.relevance.reward_moments": ("f", (4,), None),
    "rl.relevance.input_mean": ("f", ("a+1", "L"), None),
    "rl.relevance.input_square": ("f", ("a+1", "L"), None),
    "rl.relevance.input_reward": ("f", ("a+1", "L"), None),
    "rl.relevance.reward_mean": ("f", ("a+1",), None),
    "rl.relevance.reward_square": ("f", ("a+1",), None),
    "rl.relevance.weights": ("f", ("L",), lambda z: (0, 1)),
    "rl.relevance.controllable": ("f", ("L",), lambda z: (0, np.inf)),
    "rl.relevance.predictive": ("f", ("L",), lambda z: (0, np.inf)),
    "rl.relevance.scalars": ("f", (2,), lambda z: (0, np.inf)),
    # The coarse-coded value (file version 4 on): C = action slots and D = code length, both
    # 0 when it is off.
    "rl.coarse.theta": ("f", ("C", "D"), None),
    "rl.coarse.previous_phi": ("f", ("D",), None),
    "rl.coarse.scalars": ("f", (2,), lambda z: [(-1, 1), (0, 1)]),  # best reward, has phi
    "rl.coarse.trace": ("f", ("C", "D"), None),  # eligibility traces (file version 5 on)
    "rl.coarse.visits": ("f", ("C", "D"), None),  # pseudo-counts' unit codes (version 6 on)
    "rl.coarse.reward_weights": ("f", ("D",), None),  # the reward potential's (version 7 on)
    "rl.coarse.reward_moments": ("f", (3,), None),
    "rl.coarse.persistence_moments": ("f", (3,), None),  # of r_hat (version 12 on)
    # The lookahead's conjunction model (file version 15 on): B = buckets and E = action slots
    # (and one more, the baseline, with Config.conjunction_baseline) when
    # Config.conjunction_effect > 0 (with the coarse value), both 0 otherwise.
    "rl.conjunctions.theta": ("f", ("B", "E"), None),
    # previous action, has previous, attended, last pair, width
    "rl.scalars": (
        "i",
        (5,),
        lambda z: [(-1, z["a"] - 1), (0, 1), (-1, z["l"] - 1), (-1, z["p"] - 1), (0, z["L"])],
    ),
}


_SINCE = {
    name: {
        "rl.coarse.trace": 5,
        "rl.coarse.visits": 6,
        "rl.coarse.reward_weights": 7,
        "rl.coarse.reward_moments": 7,
        "rl.coarse.persistence_moments": 12,
    }.get(name, 4 if name.startswith("rl.coarse.") else 3)
    for name in _ARRAYS
    if name.startswith(
        ("rl.relevance.", "rl.cause_n", "rl.cause_c", "rl.context", "rl.previous_f", "rl.coarse.")
    )
} | {"rl.reward_effect": 11, "rl.one_time_reward": 11, "rl.conjunctions.theta": 15}
"""The file version each array first appears in (arrays not named here are in every version)."""
_RETIRED_ARRAYS = {
    "rl.relevance.change_moments",
    "rl.relevance.reward_change_moments",
    "rl.relevance.reward_change_mean",
}
"""Arrays of files of versions 9-19 (the reward-predictive test on changes) that this version
neither writes nor reads: allowed in a file, left unread."""
_GENERAL_ONLY_ARRAYS = {
    name
    for name in _ARRAYS
    if name.startswith(("rl.relevance.", "rl.coarse.", "rl.conjunctions.", "rl.context"))
    or name in ("rl.previous_features", "rl.action_values", "rl.one_time_reward")
}
"""Arrays that the paper's learner, which has none of these parts, has not written since
version 20 (older files hold them, zeros, and they are read and left unused)."""


def _parts(n_observations: int, n_actions: int, config: Config) -> dict[str, int]:
    """The sizes of an agent's learner: q primitive inputs (the observation for the general
    learner, none for the paper's), C coarse-value slots and D its code length, E conjunction
    slots and B buckets (each 0 where the part is not made)."""
    general = config.learner == "general"
    q = n_observations if general else 0
    coarse = general and config.coarse_weight > 0 and q > 0
    conjunctions = coarse and config.effect_lookahead > 0 and config.conjunction_effect > 0
    return {
        "q": q,
        "C": n_actions + 1 if coarse else 0,
        "D": CoarseValue.size(q) if coarse else 0,
        "E": n_actions + 2 if conjunctions else 0,  # the slots and the shared baseline
        "B": BUCKETS if conjunctions else 0,
    }


def _state_bytes(n_observations: int, n_actions: int, config: Config) -> int:
    """The memory (bytes) an agent's arrays take when made: they are allocated at their caps."""
    sensed = n_observations + n_actions
    inputs = sensed + config.max_features
    z = _parts(n_observations, n_actions, config)
    learner = z["q"] + config.max_features
    return (
        4
        * (
            inputs * inputs  # coactivity (float32)
            + config.nucleation_interval * inputs  # pending
            + config.max_features * (inputs + sensed)  # features, footprint
            + learner * 256  # the learner's causes, first allocation
        )
        + 8 * (4 * inputs + 4 * learner + 2 * config.max_features)
        + 8 * (4 * z["C"] + 2) * z["D"]  # the coarse value: weights, traces, visits, codes
        + 8 * z["E"] * z["B"]  # the conjunction model's weights
    )


def _checked_meta(path: Path, meta: dict[str, Any]) -> tuple[Config, int, int]:
    """The config and sizes of the metadata, each checked against :data:`LIMITS`."""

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
        if value > LIMITS.get(field, 2**62):
            raise bad(field, f"is {value}, more than the format's limit {LIMITS[field]}")
        sizes[field] = value
    if not isinstance(meta.get("config"), dict):
        raise bad("config", "is missing or not a table of settings")
    for field, limit in LIMITS.items():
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
    need = _state_bytes(sizes["n_observations"], sizes["n_actions"], config)
    if need > MAX_STATE_BYTES:
        raise bad(
            "config.max_features",
            f"makes an agent of {need / 2**20:.0f} MiB with {sizes['n_observations']} observations, "
            f"more than the format's limit of {MAX_STATE_BYTES / 2**20:.0f} MiB",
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
        if len(infos) > _MAX_MEMBERS:
            raise self.bad("archive", f"has {len(infos)} members, more than {_MAX_MEMBERS}")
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
        text = self.array("meta", _MAX_META_BYTES)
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
        """The state arrays of a file of ``version``, each checked against :data:`_ARRAYS`
        before and after reading."""
        general = config.learner == "general"
        table = {
            name: spec
            for name, spec in _ARRAYS.items()
            if _SINCE.get(name, 1) <= version
            and (general or version < 20 or name not in _GENERAL_ONLY_ARRAYS)
        }
        z = _parts(n_observations, n_actions, config)
        z.update(o=n_observations, a=n_actions, s=n_observations + n_actions, steps=steps)
        z.update(L=z["q"] + config.max_features)
        z["a+1"] = n_actions + 1
        headers = {name: self.header(name) for name in table}
        for size, (name, bounds) in _FREE_SIZES.items():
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
        if total > MAX_STATE_BYTES:
            largest = max(expected, key=lambda n: math.prod(expected[n]))
            raise self.bad(
                largest,
                f"makes the state {total / 2**20:.0f} MiB, more than the format's limit of "
                f"{MAX_STATE_BYTES / 2**20:.0f} MiB",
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
        """The saved world snapshot (``world.*`` members), or None; at most :data:`_MAX_WORLD_BYTES`."""
        names = [name for name in self.members if name.startswith("world.")]
        left, state = _MAX_WORLD_BYTES, {}
        for name in names:
            array = self.array(name, left)
            if array.dtype.kind not in "biufU":
                raise self.bad(name, f"is {array.dtype}, expected numbers or text")
            if array.dtype.kind == "f":  # what the world restores must be as sound as the agent
                self.check_finite(name, array)
            left -= array.nbytes
            state[name[len("world.") :]] = array
        unknown = set(self.members) - set(_ARRAYS) - _RETIRED_ARRAYS - set(names) - {"meta"}
        if unknown:
            raise self.bad(min(unknown), "is not part of a BECCA agent file")
        return state or None
