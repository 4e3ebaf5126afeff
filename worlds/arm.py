"""The planar two-link arm that the arm worlds share: its physics and its world.

:class:`ArmPhysics` names the quantities of the arm in MuJoCo (joint angles, the
held commands, the fingertip, the target) and solves its inverse kinematics;
:class:`ArmWorld` is what :class:`worlds.reach.Reach` and
:class:`worlds.arm_camera.ArmCamera` share: the step actions, their energy cost (``energy_cost``), the
target schedule and rendering. The arm itself is :func:`worlds.parts.planar_arm`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import parts
from worlds.continuous import check_magnitudes
from worlds.encoders import PopulationCode, StepActions
from worlds.options import check_option
from worlds.snapshots import Snapshots

from .closing import Closable

__all__ = ["ArmPhysics", "ArmWorld"]


class ArmPhysics:
    """A planar two-link arm in MuJoCo, with the quantities the arm worlds use named.

    Wraps ``mujoco.MjModel`` / ``mujoco.MjData`` of a model with hinges ``shoulder``
    and ``elbow`` (about z, each driven by a position actuator of the same name), a
    site ``fingertip`` at the end of the forearm and a mocap body ``target``. Raw
    MuJoCo rather than ``dm_control.mujoco.Physics``: a world step is a few
    microseconds of physics, and named indexing would cost more than the physics.
    """

    def __init__(self, model: mujoco.MjModel, substeps: int) -> None:
        self.model = model
        self.data = mujoco.MjData(self.model)
        self.substeps = int(substeps)
        name2id = lambda kind, name: mujoco.mj_name2id(self.model, kind, name)  # noqa: E731
        joints = [name2id(mujoco.mjtObj.mjOBJ_JOINT, name) for name in ("shoulder", "elbow")]
        self._qpos = np.array([self.model.jnt_qposadr[j] for j in joints])
        self._fingertip = name2id(mujoco.mjtObj.mjOBJ_SITE, "fingertip")
        self._target = self.model.body_mocapid[name2id(mujoco.mjtObj.mjOBJ_BODY, "target")]
        forearm = name2id(mujoco.mjtObj.mjOBJ_BODY, "forearm")
        #: Link lengths (upper arm, forearm), metres.
        self.lengths = (
            float(self.model.body_pos[forearm, 0]),
            float(self.model.site_pos[self._fingertip, 0]),
        )
        #: Joint ranges, radians, shape (2, 2): rows shoulder, elbow; columns low, high.
        self.ranges = self.model.jnt_range[joints].copy()
        mujoco.mj_forward(self.model, self.data)
        #: The shoulder's position, metres.
        self.origin = self.data.xpos[name2id(mujoco.mjtObj.mjOBJ_BODY, "upper_arm")].copy()

    @property
    def timestep(self) -> float:
        """Seconds of simulated time per :meth:`step`."""
        return self.substeps * float(self.model.opt.timestep)

    def reset(self, angles: np.ndarray) -> None:
        """Put the arm at rest at ``angles`` (radians), holding them."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qpos] = angles
        self.data.ctrl[:] = angles
        mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)

    def joint_angles(self) -> np.ndarray:
        """Shoulder and elbow angles, radians."""
        return self.data.qpos[self._qpos].copy()

    def command(self) -> np.ndarray:
        """The angles the actuators are holding, radians."""
        return self.data.ctrl.copy()

    def move_command(self, displacement: np.ndarray) -> None:
        """Add ``displacement`` (radians per joint) to the commands, clipped to the joint ranges."""
        self.data.ctrl[:] = np.clip(
            self.data.ctrl + displacement, self.ranges[:, 0], self.ranges[:, 1]
        )

    def fingertip(self) -> np.ndarray:
        """The fingertip's (x, y) in the plane of the arm, metres."""
        return self.data.site_xpos[self._fingertip, :2].copy()

    def target(self) -> np.ndarray:
        """The target's (x, y), metres."""
        return self.data.mocap_pos[self._target, :2].copy()

    def target_position(self) -> np.ndarray:
        """The target's (x, y, z), metres."""
        return self.data.mocap_pos[self._target].copy()

    def set_target(self, xy: np.ndarray) -> None:
        self.data.mocap_pos[self._target, :2] = xy
        mujoco.mj_kinematics(self.model, self.data)

    def finger_to_target(self) -> np.ndarray:
        """Vector from the fingertip to the target, metres."""
        return self.target() - self.fingertip()

    def inverse_kinematics(self, xy: np.ndarray, elbow_sign: float) -> np.ndarray:
        """Joint angles (shoulder, elbow) putting the fingertip at ``xy`` (or nearest it).

        ``elbow_sign`` (+1 or -1) picks the elbow branch. Points out of reach are
        projected onto the reachable annulus; the elbow is clipped to its range and
        the shoulder angle wrapped into [-pi, pi].
        """
        l1, l2 = self.lengths
        x, y = np.asarray(xy, dtype=np.float64) - self.origin[:2]
        cos_elbow = np.clip((x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
        elbow = float(np.clip(elbow_sign * math.acos(cos_elbow), *self.ranges[1]))
        shoulder = math.atan2(y, x) - math.atan2(l2 * math.sin(elbow), l1 + l2 * math.cos(elbow))
        shoulder = (shoulder + math.pi) % (2 * math.pi) - math.pi
        return np.array([shoulder, elbow])


class ArmWorld(Closable, Snapshots, World):
    """What the arm worlds share: the arm, its step actions, their energy cost, the target schedule, rendering.

    Subclasses set :attr:`name` and :attr:`render_camera` (the camera :meth:`render`
    shows), and implement :meth:`build_scene`, :meth:`_new_target`, :meth:`_observe` and
    :meth:`_reward`.
    """

    snapshot_attributes = ("steps",)
    snapshot_physics = True

    def _mujoco_pair(self):
        return self.physics.model, self.physics.data

    render_camera: str = ""

    def __init__(
        self,
        *,
        target_period: int,
        shaping: float,
        energy_cost: float,
        magnitudes: Sequence[float],
        bins: int,
        substeps: int,
        render_size: int,
        **options: Any,
    ) -> None:
        name = self.name
        options = dict(
            target_period=check_option(
                name, "target_period", target_period, 0, 1_000_000, integer=True
            ),
            shaping=check_option(name, "shaping", shaping, 0.0, 1.0),
            energy_cost=check_option(name, "energy_cost", energy_cost, 0.0, 1.0),
            magnitudes=check_magnitudes(name, magnitudes, 0.001, 1.0, "rad"),
            bins=check_option(name, "bins", bins, 3, 25, integer=True),
            substeps=check_option(name, "substeps", substeps, 1, 50, integer=True),
            render_size=check_option(name, "render_size", render_size, 16, 480, integer=True),
            **options,
        )
        super().__init__(**options)
        self.target_period = options["target_period"]
        self.shaping = options["shaping"]
        self.energy_cost = options["energy_cost"]
        self.bins = options["bins"]
        self.render_size = options["render_size"]
        self.physics = ArmPhysics(parts.compile_model(self.build_scene()), options["substeps"])
        self.timestep = self.physics.timestep
        self.actions = StepActions(options["magnitudes"], n_axes=2)
        self.n_actions = self.actions.n_actions
        self.code = PopulationCode(0.0, 1.0, self.bins)
        self._max_step = max(options["magnitudes"])
        self._renderer = None
        self.steps = 0

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        low, high = self.physics.ranges.T
        self.physics.reset(self.rng.uniform(low, high))
        self.steps = 0
        self._new_target()
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        displacement = self.actions.decode(action)
        self.physics.move_command(displacement)
        self.physics.step()
        reward = (
            self._reward() - self.energy_cost * float(np.abs(displacement).sum()) / self._max_step
        )
        self.steps += 1
        if self.target_period and self.steps % self.target_period == 0:
            self._new_target()
        return self._observe(), float(np.clip(reward, -1.0, 1.0))

    def _expert_toward(self, angles: np.ndarray) -> np.ndarray:
        """The one command that brings the held command closest to ``angles``."""
        return self.actions.encode(angles - self.physics.command())

    def render(self) -> np.ndarray:
        """The scene from the ``render_camera``, uint8 (render_size, render_size, 3)."""
        if self._renderer is None:
            from worlds.render import OffscreenCamera

            self._renderer = OffscreenCamera(
                self.physics.model,
                self.physics.data,
                self.render_camera,
                self.render_size,
                self.render_size,
            )
        return self._renderer.frame()

    def state(self) -> dict[str, Any]:
        return {
            "joint_angles": self.physics.joint_angles().round(5).tolist(),
            "command": self.physics.command().round(5).tolist(),
            "fingertip": self.physics.fingertip().round(5).tolist(),
            "target": self.physics.target().round(5).tolist(),
        }

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _joint_fractions(self) -> np.ndarray:
        """Joint angles scaled from their ranges to [0, 1]."""
        low, high = self.physics.ranges.T
        return (self.physics.joint_angles() - low) / (high - low)

    def build_scene(self):
        """The scene: a PyMJCF root of :mod:`worlds.parts`, or the path of an MJCF file, with the names :class:`ArmPhysics` needs."""
        raise NotImplementedError

    def _new_target(self) -> None:
        raise NotImplementedError

    def _observe(self) -> np.ndarray:
        raise NotImplementedError

    def _reward(self) -> float:
        raise NotImplementedError
