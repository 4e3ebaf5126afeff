"""World snapshots, so that a saved run resumes exactly where it stopped.

:class:`Snapshots` implements :meth:`becca.World.snapshot` and
:meth:`becca.World.restore` for a world from three parts: its random generator, the
attributes it names in :attr:`Snapshots.snapshot_attributes` (a position, a target,
a queue of delayed rewards) and, for a MuJoCo world, the simulator's integration state
(``mujoco.mj_getState`` with ``mjSTATE_INTEGRATION``: time, positions, velocities,
actuator activations, controls, mocap poses, applied forces).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np


class Snapshots:
    """Mixin for a :class:`becca.World`: snapshot and restore by the parts the world names.

    Class attributes:
        snapshot_attributes: names of the attributes that, with the generator and the
            physics, make up the world's state.
        snapshot_physics: True for a MuJoCo world: its simulator state is part of the
            snapshot (the model and data are ``self.model`` and ``self.data``, or what
            :meth:`_mujoco_pair` returns).
    """

    snapshot_attributes: tuple[str, ...] = ()
    snapshot_physics: bool = False

    def snapshot_ranges(self) -> dict[str, Any]:
        """The range each attribute of :attr:`snapshot_attributes` may take, checked by
        :meth:`restore`: ``{name: (low, high)}``, or a list of ranges, one per element. An
        attribute not named here is only checked to be finite."""
        return {}

    def _mujoco_pair(self) -> tuple[Any, Any]:
        """The world's (MjModel, MjData); MuJoCo worlds with other attribute names override this."""
        return self.model, self.data

    def snapshot(self) -> dict[str, np.ndarray]:
        snapshot = self.generator_snapshot()
        for name in self.snapshot_attributes:
            value = getattr(self, name)
            snapshot[f"attr.{name}"] = np.array(list(value) if isinstance(value, deque) else value)
        if self.snapshot_physics:
            import mujoco

            model, data = self._mujoco_pair()
            state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
            mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            snapshot["physics"] = state
        return snapshot

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        def bad(key: str, problem: str) -> ValueError:
            return ValueError(f"world {self.name!r}: snapshot {key!r} {problem}")

        values = {}
        ranges = self.snapshot_ranges()
        for name in self.snapshot_attributes:
            key = f"attr.{name}"
            if key not in snapshot:
                raise bad(key, "is missing (saved by another world?)")
            current, saved = getattr(self, name), np.asarray(snapshot[key])
            if saved.dtype.kind in "biuf":
                _check_values(bad, key, saved, ranges.get(name))
            if isinstance(current, deque):
                values[name] = deque(float(v) for v in saved.ravel())
            elif isinstance(current, np.ndarray):
                if saved.shape != current.shape:
                    raise bad(key, f"has shape {saved.shape}, expected {current.shape}")
                values[name] = saved.astype(current.dtype)
            elif isinstance(current, (bool, np.bool_)):
                values[name] = bool(saved)
            elif isinstance(current, (int, np.integer)):
                values[name] = int(saved)
            else:
                values[name] = float(saved)
        if self.snapshot_physics:
            import mujoco

            model, data = self._mujoco_pair()
            size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION)
            state = np.asarray(snapshot.get("physics", np.zeros(0)), dtype=np.float64)
            if state.shape != (size,):
                raise bad("physics", f"has shape {state.shape}, this model's state is ({size},)")
            mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_forward(model, data)
        self.restore_generator(snapshot)
        for name, value in values.items():
            setattr(self, name, value)


def _check_values(bad, key: str, saved: np.ndarray, ranges) -> None:
    """``bad(key, ...)`` at the first value of ``saved`` that is not finite or not in ``ranges``
    (``(low, high)`` for all, a list of them one per element, or None for finite only)."""
    flat = saved.astype(np.float64).ravel()
    if not np.isfinite(flat).all():
        i = int(np.flatnonzero(~np.isfinite(flat))[0])
        raise bad(key, f"has a non-finite value ({flat[i]}) at index {i}")
    if ranges is None or not flat.size:
        return
    low, high = np.array(ranges if isinstance(ranges, list) else [ranges], dtype=float).T
    outside = np.flatnonzero((flat < low) | (flat > high))
    if outside.size:
        i = int(outside[0])
        lo, hi = (low[i], high[i]) if low.size > 1 else (low[0], high[0])
        raise bad(key, f"has {flat[i]:g} at index {i}, expected {lo:g} to {hi:g}")
