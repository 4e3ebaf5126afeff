"""What reading a BECCA log gives: a whole run as an :class:`Episode` of numpy arrays
(:func:`testbed.logs.read`), one step as a :class:`StepRecord` (:func:`testbed.logs.iter_steps`)
and the agent snapshots attached to it (:class:`Snapshot`); and how a step's decoded messages
become a record (:func:`step_record`) and a state key's values an array (:func:`stack_values`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .schemas import StateField

__all__ = ["Episode", "StepRecord", "Snapshot"]

_CHANNELS = {"mono8": 1, "rgb8": 3, "rgba8": 4}  # Foxglove RawImage encoding -> channels


@dataclass
class StepRecord:
    """One step of a log, as :func:`iter_steps` yields it.

    ``time`` is the log time in seconds; ``agent`` holds ``attended_feature`` (-1 for
    none), ``n_groups``, ``n_features``, ``n_pairs``, ``active_features`` and
    ``activity``; ``frame`` is the camera image (H, W, C) uint8 and ``view`` the
    pixel view (n, n) uint8, each None when not recorded at this step.
    """

    step: int
    time: float
    observation: np.ndarray
    action: np.ndarray
    reward: float
    state: dict[str, Any]
    agent: dict[str, Any]
    frame: np.ndarray | None = None
    view: np.ndarray | None = None


@dataclass(frozen=True)
class Snapshot:
    """An agent snapshot attached to a log: taken after ``steps`` steps, ``size`` bytes."""

    steps: int
    name: str
    size: int


@dataclass
class Episode:
    """A whole recorded run.

    Arrays have one row per recorded step (T rows): ``steps`` (T,) the step indices,
    ``times`` (T,) log times in seconds, ``observations`` (T, n_observations),
    ``actions`` (T, n_actions), ``rewards`` (T,). ``states`` maps each key of
    ``world.state()`` to a (T, ...) array (a list when its shape varies).
    ``agent`` maps ``attended_feature`` (-1 for none), ``n_groups``, ``n_features``,
    ``n_pairs`` to (T,) int arrays and ``active_features``, ``activity`` to lists of
    T arrays. ``frames`` (F, H, W, C) and ``views`` (V, n, n) are uint8 images with
    their step indices in ``frame_steps`` and ``view_steps`` (None unless read with
    ``images=True``). ``metadata`` is the start record, ``end`` the end record (None
    when the run was killed), ``snapshots`` the attached agent snapshots.
    """

    path: Path
    metadata: dict[str, Any]
    end: dict[str, Any] | None
    steps: np.ndarray
    times: np.ndarray
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    states: dict[str, Any]
    agent: dict[str, Any]
    snapshots: list[Snapshot] = field(default_factory=list)
    frames: np.ndarray | None = None
    frame_steps: np.ndarray | None = None
    views: np.ndarray | None = None
    view_steps: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.steps.shape[0])

    @property
    def complete(self) -> bool:
        """True when the recorder finished the file (the run ended, normally or not, without being killed)."""
        return self.end is not None

    @property
    def world(self) -> str:
        return self.metadata["world"]

    @property
    def world_seed(self) -> int | None:
        """The seed ``world.reset`` got (None: unseeded)."""
        return self.metadata["world_seed"]

    @property
    def run_seed(self) -> int | None:
        """The run's seed as its caller gave it (``becca run --seed``, a sweep's cell), from which
        the world's and the agent's were derived; None when the caller recorded none."""
        return self.metadata.get("run_seed")

    @property
    def initial_observation(self) -> np.ndarray:
        """The observation ``world.reset`` returned, before the first step."""
        return np.asarray(self.metadata["initial_observation"], dtype=np.float64)


def _vector(values) -> np.ndarray:
    return np.array(values, dtype=np.float64)


def _image(message) -> np.ndarray:
    channels = _CHANNELS.get(message.encoding)
    if channels is None or len(message.data) != message.height * message.width * channels:
        raise ValueError(
            f"an image of encoding {message.encoding!r}, {message.height}x{message.width}, "
            f"{len(message.data)} bytes: expected {', '.join(_CHANNELS)} of that size"
        )
    image = np.frombuffer(message.data, dtype=np.uint8).reshape(
        message.height, message.width, channels
    )
    return image[:, :, 0] if channels == 1 else image


def _state(message, fields: list[StateField]) -> dict[str, Any]:
    state: dict[str, Any] = {}
    for f in fields:
        value = getattr(message, f.field)
        if f.kind == "doubles":
            array = _vector(value)
            state[f.key] = array.reshape(f.shape) if array.size == int(np.prod(f.shape)) else array
        elif f.kind == "strings":
            state[f.key] = list(value)
        else:
            state[f.key] = value
    return state


def step_record(
    step: int, messages: dict[str, Any], fields: list[StateField], step_ns: int
) -> StepRecord:
    """The :class:`StepRecord` of step ``step`` from its decoded ``messages`` by topic."""
    agent = messages["/agent"]
    return StepRecord(
        step=step,
        time=(step + 1) * step_ns * 1e-9,
        observation=_vector(messages["/observation"].values),
        action=_vector(messages["/action"].values),
        reward=messages["/reward"].value,
        state=_state(messages["/world/state"], fields),
        agent={
            "attended_feature": agent.attended_feature,
            "n_groups": agent.n_groups,
            "n_features": agent.n_features,
            "n_pairs": agent.n_pairs,
            "active_features": np.array(agent.active_features, dtype=np.int64),
            "activity": _vector(agent.activity),
        },
        frame=_image(messages["/camera"]) if "/camera" in messages else None,
        view=_image(messages["/view"]) if "/view" in messages else None,
    )


def stack_values(values: list, kind: str) -> Any:
    """One state key's values over the steps as an array of its kind (a list when shapes vary)."""
    if kind == "doubles":
        shapes = {np.shape(v) for v in values}
        return np.stack(values) if len(shapes) == 1 and values else values
    if kind == "strings":
        return values
    dtype = {"double": np.float64, "int": np.int64, "bool": bool, "string": str}[kind]
    return np.array(values, dtype=dtype)
