"""What reading a BECCA log gives: a whole run as an :class:`Episode` of numpy arrays
(:func:`testbed.logs.read`), one step as a :class:`StepRecord` (:func:`testbed.logs.iter_steps`)
and the agent snapshots attached to it (:class:`Snapshot`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Episode", "StepRecord", "Snapshot"]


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
