"""What a world's ``state()`` may hold, as the typed fields a log records.

``World.state()`` returns a small dict of numbers, bools, strings, lists of strings
or arrays of numbers, possibly nested. :func:`state_fields` flattens it to one
typed :class:`StateField` per key; the recorder (:mod:`testbed.logs`) writes one
protobuf field each, and the world checker (:func:`worlds.check`) uses the same
function to tell a world author which value cannot be recorded.
"""

from __future__ import annotations

import keyword
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["StateField", "flatten_state", "state_fields"]


@dataclass(frozen=True)
class StateField:
    """One field of the world-state message: ``key`` in ``world.state()``, protobuf ``field`` name, ``kind``, ``shape``.

    ``kind`` is one of double, int, bool, string (scalars), doubles, strings (flattened
    arrays; ``shape`` is the array's shape in the first state, () for scalars).
    """

    key: str
    field: str
    kind: str
    shape: tuple[int, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "field": self.field, "kind": self.kind, "shape": list(self.shape)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> StateField:
        return cls(d["key"], d["field"], d["kind"], tuple(d["shape"]))


def flatten_state(state: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``state`` with nested dicts flattened to dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``)."""
    flat: dict[str, Any] = {}
    for key, value in state.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten_state(value, name + "."))
        else:
            flat[name] = value
    return flat


def _kind(key: str, value: Any) -> tuple[str, tuple[int, ...]]:
    if value is None:
        return "double", ()
    if isinstance(value, (bool, np.bool_)):
        return "bool", ()
    if isinstance(value, (int, np.integer)):
        return "int", ()
    if isinstance(value, (float, np.floating)):
        return "double", ()
    if isinstance(value, str):
        return "string", ()
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        return "strings", (len(value),)
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"world state {key!r}: cannot record a {type(value).__name__}; expected a number, a bool, a string, "
            "a list of strings or an array of numbers"
        ) from None
    return "doubles", array.shape


def state_fields(state: dict[str, Any]) -> list[StateField]:
    """The fields of the state message for a world whose first state is ``state``.

    Keys become protobuf field names: characters other than letters, digits and ``_``
    become ``_``; names that would clash (with ``timestamp``, ``step``, a keyword or
    each other) get a ``state_`` prefix or a numeric suffix.
    """
    taken = {"timestamp", "step"}
    fields = []
    for key, value in flatten_state(state).items():
        name = re.sub(r"\W", "_", str(key), flags=re.ASCII) or "_"
        if name[0].isdigit() or name in taken or keyword.iskeyword(name):
            name = "state_" + name
        base, n = name, 1
        while name in taken:
            n += 1
            name = f"{base}_{n}"
        taken.add(name)
        kind, shape = _kind(key, value)
        fields.append(StateField(str(key), name, kind, tuple(int(s) for s in shape)))
    return fields
