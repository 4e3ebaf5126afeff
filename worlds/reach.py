"""reach: a two-link planar arm that must bring its fingertip to a target.

The arm (:func:`worlds.parts.planar_arm`, in the scene of :func:`scene`) turns in the
horizontal plane about two hinges, the shoulder (range [-180, 180] degrees) and the
elbow ([-160, 160] degrees), each held by a position actuator. Links are 0.12 m long, so the fingertip reaches 0.24 m from
the shoulder. The target is a disc of radius ``target_size`` that appears at a random
place 0.05 to 0.22 m from the shoulder and jumps to a new one every
``target_period`` steps.

Each step the actions move the actuators' commands (the angles the joints are asked
to hold) by signed steps of ``magnitudes`` radians (:class:`worlds.encoders.StepActions`,
per joint ``[+m1, +m2, ..., -m1, -m2, ...]``), then the physics runs ``substeps``
MuJoCo steps of 10 ms.

Observation: five quantities, each scaled to [0, 1] by its range and encoded by the
same ``PopulationCode(0, 1, bins)`` (``bins`` overlapping triangular bins, centres
evenly spaced over the range), concatenated in this order:

====================  =============================================  ===========
quantity              range mapped to [0, 1]                          elements
====================  =============================================  ===========
shoulder angle        [-pi, pi] rad                                   bins
elbow angle           [-160, 160] deg                                 bins
direction x           [-1, 1] (unit vector fingertip -> target)       bins
direction y           [-1, 1]                                         bins
distance              sqrt(distance / 0.46 m), so the bins are        bins
                      densest near the target
====================  =============================================  ===========

Reward, in [-1, 1]: 1 when the fingertip is within ``target_size`` of the target's
centre, else ``shaping * max(0, 1 - (distance - target_size) / 0.24 m)``; minus
``effort * sum(|steps|) / max(magnitudes)``, the cost of the commands issued.

The expert solves the arm's inverse kinematics analytically (on the elbow branch
nearer the current command) and issues the one command that brings the commands
closest to that solution.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import mujoco
import numpy as np

from becca.world import World
from worlds import parts, register
from worlds.classic.options import check_option
from worlds.continuous import check_magnitudes
from worlds.encoders import PopulationCode, StepActions

# Distance from the shoulder at which targets appear, metres.
TARGET_RADII = (0.05, 0.22)


def scene():
    """The reach scene (:mod:`worlds.parts`): the arm on a checkered floor seen from above, and a green target disc.

    As plain MJCF: ``assets/scenes/reach.xml`` (``scripts/export_scenes.py``).

    The shoulder is 1 cm above the floor at the origin; the camera ``top`` looks down
    from 0.75 m; the target is a mocap body ``target`` with a disc geom ``target``
    (radius 0.04 m, which :class:`Reach` sets to its ``target_size``). No gravity and no
    contacts: the arm only turns.
    """
    root = parts.scene("reach", timestep=0.01, gravity=False, contact=False, headlight=(0.4, 0.6))
    parts.light(root, "top", pos=(0, 0, 1), direction=(0, 0, -1))
    root.worldbody.add("camera", name="top", pos=(0, 0, 0.75), quat=(1, 0, 0, 0), fovy=45)
    checker = parts.material(
        root, "floor", checker=((0.15, 0.2, 0.25), (0.2, 0.25, 0.3)), texrepeat=(6, 6)
    )
    parts.floor(root, half_size=0.3, grid=0.1, material=checker)
    parts.planar_arm(root, height=0.01, base_top=0.02)
    parts.target_marker(
        root, pos=(0.15, 0, 0.01), type="cylinder", size=(0.04, 0.002), rgba=(0.2, 0.8, 0.3, 0.8)
    )
    return root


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


class ArmWorld(World):
    """What the arm worlds share: the arm, its step actions, effort, the target schedule, rendering.

    Subclasses set :attr:`name` and :attr:`render_camera` (the camera :meth:`render`
    shows), and implement :meth:`build_scene`, :meth:`_new_target`, :meth:`_observe` and
    :meth:`_reward`.
    """

    render_camera: str = ""

    def __init__(
        self,
        *,
        target_period: int,
        shaping: float,
        effort: float,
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
            effort=check_option(name, "effort", effort, 0.0, 1.0),
            magnitudes=check_magnitudes(name, magnitudes, 0.001, 1.0, "rad"),
            bins=check_option(name, "bins", bins, 3, 25, integer=True),
            substeps=check_option(name, "substeps", substeps, 1, 50, integer=True),
            render_size=check_option(name, "render_size", render_size, 16, 480, integer=True),
            **options,
        )
        super().__init__(**options)
        self.target_period = options["target_period"]
        self.shaping = options["shaping"]
        self.effort = options["effort"]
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
        self.rng = np.random.default_rng(seed)
        low, high = self.physics.ranges.T
        self.physics.reset(self.rng.uniform(low, high))
        self.steps = 0
        self._new_target()
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        displacement = self.actions.decode(action)
        self.physics.move_command(displacement)
        self.physics.step()
        reward = self._reward() - self.effort * float(np.abs(displacement).sum()) / self._max_step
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


@register("reach", "two-link planar arm brings its fingertip to a target that jumps on a schedule")
class Reach(ArmWorld):
    """The reach world; see the module docstring for observations, actions and reward.

    Options (validated; the error names the allowed range):
        target_size: radius within which the reward is 1, metres, [0.005, 0.1].
        target_period: steps between target jumps, [0, 1e6]; 0 moves it only at reset.
        shaping: reward scale of the distance shaping outside the target, [0, 1].
        effort: cost of a full-size step, [0, 1].
        magnitudes: step sizes of the commands, 1 to 6 values in [0.001, 1] rad.
        bins: population-code bins per observed quantity, [3, 25].
        substeps: 10 ms physics steps per world step, [1, 50].
        render_size: side of the :meth:`render` frame, pixels, [16, 480].
    """

    name = "reach"
    render_camera = "top"

    def __init__(
        self,
        *,
        target_size: float = 0.04,
        target_period: int = 100,
        shaping: float = 0.5,
        effort: float = 0.1,
        magnitudes: Sequence[float] = (0.05, 0.2),
        bins: int = 7,
        substeps: int = 5,
        render_size: int = 200,
    ) -> None:
        target_size = check_option(self.name, "target_size", target_size, 0.005, 0.1)
        super().__init__(
            target_size=target_size,
            target_period=target_period,
            shaping=shaping,
            effort=effort,
            magnitudes=magnitudes,
            bins=bins,
            substeps=substeps,
            render_size=render_size,
        )
        self.target_size = target_size
        model = self.physics.model
        model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "target"), 0] = (
            target_size
        )
        self.reach = sum(self.physics.lengths)
        self.max_distance = self.reach + TARGET_RADII[1]
        self.n_observations = 5 * self.bins

    def build_scene(self):
        return scene()

    def _new_target(self) -> None:
        radius = self.rng.uniform(*TARGET_RADII)
        angle = self.rng.uniform(-math.pi, math.pi)
        self.physics.set_target(
            self.physics.origin[:2] + radius * np.array([math.cos(angle), math.sin(angle)])
        )

    def _observe(self) -> np.ndarray:
        offset = self.physics.finger_to_target()
        distance = float(np.hypot(*offset))
        direction = offset / distance if distance > 0 else np.zeros(2)
        fractions = np.concatenate(
            [
                self._joint_fractions(),
                (direction + 1.0) / 2.0,
                [math.sqrt(min(distance / self.max_distance, 1.0))],
            ]
        )
        return self.code.encode(fractions).ravel()

    def distance(self) -> float:
        """Fingertip to target centre, metres."""
        return float(np.hypot(*self.physics.finger_to_target()))

    def _reward(self) -> float:
        distance = self.distance()
        if distance <= self.target_size:
            return 1.0
        return self.shaping * max(0.0, 1.0 - (distance - self.target_size) / self.reach)

    def expert_action(self) -> np.ndarray:
        command = self.physics.command()
        elbow_sign = 1.0 if command[1] >= 0 else -1.0
        return self._expert_toward(
            self.physics.inverse_kinematics(self.physics.target(), elbow_sign)
        )

    def state(self) -> dict[str, Any]:
        return {**super().state(), "distance": round(self.distance(), 5)}
