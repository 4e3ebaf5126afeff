"""The world adapter interface: the only way the agent meets a world.

A world is anything with the attributes and methods of :class:`World`. The agent
never sees it directly; the runner (:func:`becca.run`) passes observations and
rewards to the agent and the agent's actions back to the world.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np


class World:
    """Base class of every BECCA world.

    Attributes:
        name: the registry name of the world, e.g. ``"grid_1D"``.
        n_observations: length of the observation vector; every element in [0, 1].
        n_actions: length of the action vector; every element in [0, 1]. Worlds with
            discrete actions treat element ``i`` > 0.5 as "command ``i`` issued".
        options: the keyword options the world was made with (for logs and sweeps).
        timestep: simulated seconds per step, or ``None`` for worlds without a clock
            (logs then use the step index at a fixed rate).
        reward_band: where the reward is earned, for reports: ``(low, high)`` of the
            world's gaze (one axis), a pair of them (two axes), or a dict ``{state key:
            [low, high]}``; ``None`` when the world does not say (the report then looks
            for an option ``reward_band``).
        episodes: for worlds that wrap an episodic task and restart it on their own
            (the dm_control and Gymnasium adapters), the number of episodes that ended;
            ``None`` for continuing worlds. The runner reports it in
            ``RunResult.extra["episodes"]``.

    A world draws all its randomness from the generator seeded in :meth:`reset`, so
    the same seed and the same actions give the same observations and rewards.
    """

    name: str = "world"
    n_observations: int = 0
    n_actions: int = 0
    timestep: float | None = None
    reward_band: Any = None
    episodes: int | None = None
    options: dict[str, Any] = {}  # replaced per world in __init__; here for worlds that skip it

    def __init__(self, **options: Any) -> None:
        self.options = dict(options)
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Start over and return the first observation, shape (n_observations,), in [0, 1]."""
        raise NotImplementedError

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        """Apply ``action`` (shape (n_actions,), in [0, 1]); return (observation, reward in [-1, 1])."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what the world holds (renderers, simulators). Safe to call twice."""

    # Optional hooks -----------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """An RGB frame, uint8 of shape (height, width, 3), of what a person would want to see; or None."""
        return None

    def pixel_view(self) -> np.ndarray | None:
        """What the agent's low-resolution eye sees, an (n, n) array in [0, 1], for logs and replay.

        None (the default) for worlds that have no such view.
        """
        return None

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Where the world's camera (the agent's eye) is and how it is turned, in the world frame.

        ``(position, rotation)``: position (3,) in metres and rotation a unit quaternion
        (w, x, y, z) of the camera's frame (MuJoCo's camera axes: it looks along -z, +y
        up). Logs publish it as a ``foxglove.FrameTransform``. None (the default) for
        worlds without a camera.
        """
        return None

    def observation_names(self) -> list[str]:
        """A name for each observation element, for logs, e.g. ``pixel[0,2]``; default ``observation[i]``."""
        return [f"observation[{i}]" for i in range(self.n_observations)]

    def action_names(self) -> list[str]:
        """A name for each action element, for logs; default ``action[i]``."""
        return [f"action[{i}]" for i in range(self.n_actions)]

    def expert_action(self) -> np.ndarray:
        """A hand-written controller's action for the current state (may use privileged state).

        Worlds without an expert leave this unimplemented; see :attr:`has_expert`.
        """
        raise NotImplementedError(f"world {self.name!r} has no expert")

    @property
    def has_expert(self) -> bool:
        """True when the world overrides :meth:`expert_action`."""
        return type(self).expert_action is not World.expert_action

    def state(self) -> dict[str, Any]:
        """A small dict of the world's true state (numbers or short lists), for logs."""
        return {}

    def snapshot(self) -> dict[str, np.ndarray]:
        """Everything the world's future depends on, as arrays by name: its random generator
        (see :meth:`generator_snapshot`) and its state (a position, MuJoCo's physics state).

        :meth:`restore` of a world made with the same options then continues exactly as
        this one would have: the same actions give the same observations and rewards.
        Worlds that cannot snapshot leave this unimplemented; see :attr:`can_snapshot`.
        """
        raise NotImplementedError(
            f"world {self.name!r} cannot snapshot its state; a resumed run restarts it from reset(seed)"
        )

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        """Continue from ``snapshot`` (from :meth:`snapshot` of a world with the same options).

        Raises ``ValueError`` naming the part of the snapshot that does not fit.
        """
        raise NotImplementedError(
            f"world {self.name!r} cannot snapshot its state; a resumed run restarts it from reset(seed)"
        )

    @property
    def can_snapshot(self) -> bool:
        """True when the world overrides :meth:`snapshot` and :meth:`restore`."""
        return type(self).snapshot is not World.snapshot and type(self).restore is not World.restore

    def generator_snapshot(self) -> dict[str, np.ndarray]:
        """The state of :attr:`rng` as ``{"rng": JSON text}``, for :meth:`snapshot`."""
        return {"rng": np.array(json.dumps(self.rng.bit_generator.state))}

    def restore_generator(self, snapshot: dict[str, np.ndarray]) -> None:
        """Set :attr:`rng` from :meth:`generator_snapshot`'s ``"rng"``; ``ValueError`` when it does not fit."""
        try:
            state = json.loads(str(snapshot["rng"]))
            rng = np.random.default_rng()
            rng.bit_generator.state = state
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(
                f"world {self.name!r}: snapshot 'rng' is not a generator state ({error})"
            ) from None
        self.rng = rng

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        opts = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        return f"{type(self).__name__}({opts})"
