"""tracking: a camera head keeps a target that wanders over a wall in the middle of its view.

The worked example of docs/authoring-worlds.md: a world composed of
:mod:`worlds.parts` and the shared encoders, with nothing of its own but the task. Its
physics (:class:`TrackingPhysics`) names the quantities of the scene (the head's angles and
commands, the disc's place, the angle from the optical axis to the disc); the task
(:class:`Tracking`) says how an episode starts, how the disc wanders, what is observed and
what is rewarded.

Scene (:func:`scene`): the pan-tilt head of the mural world
(:func:`~worlds.parts.pan_tilt_head`) at the origin, looking along +x at a white
matte wall 2 m away (:func:`~worlds.parts.textured_wall`); on the wall a black disc
(:func:`~worlds.parts.target_marker`) of radius ``target_size`` wanders: each step it
moves ``speed`` metres along a heading that turns by a normal random angle of
standard deviation ``turn`` radians, and bounces off the edges of its area (1.6 m x
1.0 m around the wall's centre, which the head can follow everywhere). Each run
starts with the disc in view, at most 0.15 rad off the optical axis in each axis.

Actions (``4 * len(magnitudes)``, :class:`~worlds.encoders.StepActions` order, pan
first): move the servo command of pan (positive turns the view right), then of
tilt (positive turns it up), by each of ``magnitudes`` radians, then by minus each.
The physics runs ``substeps`` steps of 2 ms, long enough for the critically damped
servos to settle.

Observation (``2 * n_pixels**2``): the camera frame (``resolution`` pixels square,
40 degrees field of view, about 1.5 m of the wall) pixelized to ``n_pixels`` x
``n_pixels`` superpixels and followed by their complements
(:func:`~worlds.encoders.pixelize`, :func:`~worlds.encoders.with_complements`).

Reward, in [-1, 1]: 1 while the disc's centre is within ``tolerance`` degrees of the
optical axis, else 0; minus ``energy_cost`` x (sum of |steps|) / largest magnitude.

Expert: the servo commands that point the optical axis at the disc, approached by
the one command that closes the remaining angle most.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import parts, register
from worlds.continuous import check_magnitudes
from worlds.encoders import StepActions
from worlds.options import accepts_renamed_options, check_option
from worlds.render import ensure_backend
from worlds.snapshots import Snapshots

from .closing import Closable

# The wall's face is at x = WALL_DISTANCE, metres; the disc stays in |y| <= AREA[0], |z| <= AREA[1].
WALL_DISTANCE = 2.0
AREA = (0.8, 0.5)
FOVY = 40.0
# Joint ranges: enough to point at every corner of the area (atan(0.8 / 2) = 0.38 rad).
PAN_RANGE, TILT_RANGE = 0.45, 0.3
# At reset the head points this far (radians, at most, per axis) from the disc: it starts in view.
START_ERROR = 0.15


def scene(resolution: int = 48, target_size: float = 0.1):
    """The tracking scene (:mod:`worlds.parts`): head, white wall 2 m away, black target disc of radius ``target_size`` m, one light.

    As plain MJCF: ``assets/scenes/tracking.xml`` (``scripts/export_scenes.py``).

    Names: the head's (``pan``, ``tilt``, camera ``eye``), geom ``wall``, mocap body and
    disc geom ``target``. The wall (6 m x 5 m) fills the view at every reachable angle.
    """
    root = parts.scene("tracking", timestep=0.002, headlight=None, offscreen=resolution)
    parts.light(
        root, "sun", pos=(0, 0, 3), direction=(1, 0, 0), ambient=0.2, diffuse=0.8, specular=0
    )
    white = parts.material(root, "wall", rgba=(1, 1, 1, 1), matte=True)
    parts.textured_wall(root, distance=WALL_DISTANCE, width=6.0, height=5.0, material=white)
    # A cylinder's axis is its z: turned onto x, the disc lies flat on the wall, just in front of it.
    parts.target_marker(
        root,
        pos=(WALL_DISTANCE - 0.002, 0, 0),
        type="cylinder",
        size=(target_size, 0.001),
        rgba=(0, 0, 0, 1),
        matte=True,
        euler=(0, math.pi / 2, 0),
    )
    parts.pan_tilt_head(root, fovy=FOVY, pan_range=PAN_RANGE, tilt_range=TILT_RANGE)
    return root


class TrackingPhysics:
    """The pan-tilt head facing the wall with the disc on it, with the quantities of the task named.

    Wraps the compiled ``mujoco.MjModel`` of a tracking scene (:func:`scene`) and its
    ``MjData``: hinges ``pan`` and ``tilt`` (qpos 0 and 1) held by position servos, the camera
    ``eye`` and the mocap body ``target`` (the disc) on the wall at ``x = WALL_DISTANCE``.
    Raw MuJoCo, as :class:`worlds.arm.ArmPhysics`: a step is a few microseconds of physics.

    Attributes:
        model, data: the MuJoCo model and data.
        substeps: physics steps of ``model.opt.timestep`` (2 ms) per :meth:`step`.
        ranges: joint ranges, radians, shape (2, 2): rows pan, tilt; columns low, high.
        eye_id: MuJoCo id of the camera ``eye``.
        target_id: mocap index of the body ``target``.
    """

    def __init__(self, model, substeps: int) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.substeps = int(substeps)
        ids = lambda kind, label: mujoco.mj_name2id(model, getattr(mujoco.mjtObj, kind), label)  # noqa: E731
        self.target_id = model.body_mocapid[ids("mjOBJ_BODY", "target")]
        self.eye_id = ids("mjOBJ_CAMERA", "eye")
        self.ranges = model.jnt_range.copy()  # rows pan, tilt; radians

    @property
    def timestep(self) -> float:
        """Seconds of simulated time per :meth:`step`."""
        return self.substeps * float(self.model.opt.timestep)

    def reset(self, target: np.ndarray, angles: np.ndarray) -> None:
        """The disc at ``target`` (y, z on the wall, metres), the head at rest at ``angles``
        (pan, tilt, radians) and holding them."""
        self._mujoco.mj_resetData(self.model, self.data)
        self.set_target(target)
        self.data.qpos[:2] = angles
        self.data.ctrl[:2] = angles
        self._mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        """Run the physics for ``substeps`` steps (the servos settle)."""
        self._mujoco.mj_step(self.model, self.data, nstep=self.substeps)

    def head_angles(self) -> np.ndarray:
        """(pan, tilt), radians."""
        return self.data.qpos[:2].copy()

    def command(self) -> np.ndarray:
        """The (pan, tilt) the servos are holding, radians."""
        return self.data.ctrl[:2].copy()

    def move_command(self, displacement: np.ndarray) -> None:
        """Add ``displacement`` (pan, tilt, radians) to the servo commands, clipped to the joint ranges."""
        self.data.ctrl[:2] = np.clip(
            self.data.ctrl[:2] + displacement, self.ranges[:, 0], self.ranges[:, 1]
        )

    def set_target(self, target: np.ndarray) -> None:
        """Put the disc at ``target``, (y, z) on the wall, metres."""
        self.data.mocap_pos[self.target_id, 1:] = target

    def aim(self, target: np.ndarray) -> np.ndarray:
        """(pan, tilt) radians that point the optical axis at ``target`` (y, z on the wall, metres), within the joint ranges."""
        y, z = target
        pan = math.atan2(-y, WALL_DISTANCE)
        tilt = math.atan2(z, math.hypot(WALL_DISTANCE, y))
        return np.clip([pan, tilt], self.ranges[:, 0], self.ranges[:, 1])

    def target_angle(self) -> float:
        """Angle between the optical axis and the direction to the disc's centre, radians."""
        offset = self.data.mocap_pos[self.target_id] - self.data.cam_xpos[self.eye_id]
        axis = -self.data.cam_xmat[self.eye_id].reshape(3, 3)[:, 2]
        return math.acos(float(np.clip(offset @ axis / np.linalg.norm(offset), -1.0, 1.0)))


@register(
    "tracking",
    "a camera head keeps a wandering black disc centred in its 5x5 view (50 sensors, 8 actions)",
)
class Tracking(Closable, Snapshots, World):
    """The tracking world; see the module docstring for the task.

    Options (validated; the error names the allowed range):
        speed: distance the disc moves per step, metres, [0, 0.1].
        turn: standard deviation of the disc's turn per step, radians, [0, 3.2].
        target_size: radius of the disc, metres, [0.02, 0.3].
        tolerance: rewarded angle from the optical axis to the disc's centre, degrees, [0.5, 20].
        energy_cost: cost of a largest step, [0, 1].
        magnitudes: servo command steps, 1 to 6 values in [0.001, 0.3] rad.
        n_pixels: superpixels per side of the view, [2, 16].
        resolution: camera image side, pixels, [max(n_pixels, 16), 128].
        substeps: 2 ms physics steps per world step, [10, 500].
    """

    snapshot_attributes = ("_target", "_heading")
    snapshot_physics = True

    name = "tracking"

    @accepts_renamed_options
    def __init__(
        self,
        *,
        speed: float = 0.01,
        turn: float = 0.3,
        target_size: float = 0.1,
        tolerance: float = 4.0,
        energy_cost: float = 0.05,
        magnitudes: Sequence[float] = (0.02, 0.08),
        n_pixels: int = 5,
        resolution: int = 48,
        substeps: int = 25,
    ) -> None:
        name = self.name
        n_pixels = check_option(name, "n_pixels", n_pixels, 2, 16, integer=True)
        options = dict(
            speed=check_option(name, "speed", speed, 0.0, 0.1),
            turn=check_option(name, "turn", turn, 0.0, 3.2),
            target_size=check_option(name, "target_size", target_size, 0.02, 0.3),
            tolerance=check_option(name, "tolerance", tolerance, 0.5, 20.0),
            energy_cost=check_option(name, "energy_cost", energy_cost, 0.0, 1.0),
            magnitudes=check_magnitudes(name, magnitudes, 0.001, 0.3, "rad"),
            n_pixels=n_pixels,
            resolution=check_option(
                name, "resolution", resolution, max(n_pixels, 16), 128, integer=True
            ),
            substeps=check_option(name, "substeps", substeps, 10, 500, integer=True),
        )
        super().__init__(**options)
        ensure_backend()  # before anything binds PyOpenGL to a platform
        self.speed, self.turn, self.energy_cost = (
            options["speed"],
            options["turn"],
            options["energy_cost"],
        )
        self.tolerance = math.radians(options["tolerance"])
        self.n_pixels, self.substeps = n_pixels, options["substeps"]
        self.actions = StepActions(options["magnitudes"], n_axes=2)
        self.n_actions = self.actions.n_actions
        self.n_observations = 2 * n_pixels**2
        self._max_step = max(options["magnitudes"])

        self.physics = TrackingPhysics(
            parts.compile_model(scene(options["resolution"], options["target_size"])),
            self.substeps,
        )
        # The MuJoCo pair, for snapshots (worlds.snapshots.Snapshots) and for posing the head.
        self.model, self.data = self.physics.model, self.physics.data
        self.timestep = self.physics.timestep
        self.ranges = self.physics.ranges
        self._eye = parts.Eye(
            self.model, self.data, self.physics.eye_id, options["resolution"], n_pixels
        )
        self._target = np.zeros(2)  # (y, z) on the wall, metres
        self._heading = 0.0

    # The disc ------------------------------------------------------------------------------------

    def _move_target(self) -> None:
        """One step of the disc's wander: turn, move, bounce off the area's edges."""
        self._heading += self.turn * self.rng.standard_normal()
        position = self._target + self.speed * np.array(
            [math.cos(self._heading), math.sin(self._heading)]
        )
        area = np.array(AREA)
        bounced = np.abs(position) > area
        if bounced.any():
            position = np.where(bounced, np.sign(position) * 2 * area - position, position)
            direction = np.array([math.cos(self._heading), math.sin(self._heading)]) * np.where(
                bounced, -1.0, 1.0
            )
            self._heading = math.atan2(direction[1], direction[0])
        self._target = position
        self.physics.set_target(position)

    def aim(self, target: np.ndarray | None = None) -> np.ndarray:
        """(pan, tilt) radians that point the optical axis at ``target`` (y, z on the wall; default the disc), within the joint ranges."""
        return self.physics.aim(self._target if target is None else target)

    def target_angle(self) -> float:
        """Angle between the optical axis and the direction to the disc's centre, radians."""
        return self.physics.target_angle()

    # World interface ------------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> np.ndarray:
        """The disc at a random place and heading; the head still, pointed within START_ERROR radians of it in each axis."""
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self._target = self.rng.uniform(-1, 1, 2) * np.array(AREA)
        self._heading = float(self.rng.uniform(-math.pi, math.pi))
        angles = np.clip(
            self.aim() + self.rng.uniform(-START_ERROR, START_ERROR, 2),
            self.ranges[:, 0],
            self.ranges[:, 1],
        )
        self.physics.reset(self._target, angles)
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        displacement = self.actions.decode(action)
        self.physics.move_command(displacement)
        self._move_target()
        self.physics.step()
        observation = self._observe()
        reward = (
            float(self.target_angle() <= self.tolerance)
            - self.energy_cost * float(np.abs(displacement).sum()) / self._max_step
        )
        return observation, float(np.clip(reward, -1.0, 1.0))

    def _observe(self) -> np.ndarray:
        return self._eye.look()

    def expert_action(self) -> np.ndarray:
        """The one command that best closes the gap from the servo commands to :meth:`aim`; none when the disc is well inside the tolerance."""
        if self.target_angle() <= self.tolerance / 2:
            return np.zeros(self.n_actions)
        return self.actions.encode(self.aim() - self.physics.command())

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The eye's position and rotation in the world frame (see ``World.camera_pose``)."""
        return self._eye.pose()

    def observation_names(self) -> list[str]:
        """``pixel[r,c]`` for the view's superpixels, then ``complement[r,c]``."""
        return self._eye.names()

    def pixel_view(self) -> np.ndarray:
        """The last pixelized view, (n_pixels, n_pixels) in [0, 1], row 0 at the top, 1 = white."""
        return self._eye.pixels.copy()

    def render(self) -> np.ndarray:
        """The last camera frame before pixelization, uint8 RGB."""
        return self._eye.frame.copy()

    def state(self) -> dict[str, Any]:
        """Head angles (radians), the disc's place on the wall (metres) and its angle from the optical axis (degrees)."""
        pan, tilt = self.physics.head_angles()
        return {
            "pan": float(pan),
            "tilt": float(tilt),
            "target_y": float(self._target[0]),
            "target_z": float(self._target[1]),
            "target_angle": round(math.degrees(self.target_angle()), 4),
        }

    def close(self) -> None:
        eye = getattr(self, "_eye", None)
        if eye is not None:
            eye.close()
