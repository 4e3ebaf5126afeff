"""The paper's mural task in MuJoCo: a pan(-tilt) camera head servoing its gaze on a textured wall.

``worlds.make("mural")`` is the paper's visual-tracking task (Fig. 4, 5): a head
pans a camera along a wall painted white with one black vertical bar; the camera
frame is averaged down to 5x5 superpixels, and the agent is rewarded while its gaze
is on the central eighth of the wall. ``worlds.make("mural_2d")`` pans and tilts
over a square wall and rewards centring in both axes.

The scene (:func:`scene`) is made of :mod:`worlds.parts`: a pan-tilt head
(:func:`~worlds.parts.pan_tilt_head`) facing a textured wall 10 m away, lit by one
shadowless light. The head is a MuJoCo body on hinge joints driven by position
servos, so each action is a physical movement (the servo targets move and the physics
runs until the head has settled); the camera is rendered offscreen
(:mod:`worlds.render`) and pixelized with :func:`worlds.encoders.pixelize`.

The task is here (:class:`Mural`: how an episode starts, what is observed and rewarded);
the scene and :class:`~worlds.mural_physics.MuralPhysics` are in :mod:`worlds.mural_physics`,
the named textures in :mod:`worlds.textures` (all importable from here as before).

Units: the *gaze* is where the camera's optical axis meets the wall, in wall units:
``gaze_x`` is the fraction of the wall width from its left edge (0 to 1) and
``gaze_y`` the fraction of the wall height from its bottom edge. Steps are
fractions of the view's half-width (the paper's "half field of view").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import parts, register
from worlds.encoders import StepActions
from worlds.mural_physics import REQUIRED, VIEW_SIDE, MuralPhysics, scene
from worlds.options import accepts_renamed_options, check_option
from worlds.render import ensure_backend
from worlds.snapshots import Snapshots
from worlds.textures import TEXTURE_DIR, resolve_texture, textures

from .closing import Closable

__all__ = [
    "Mural",
    "MuralPhysics",
    "REQUIRED",
    "STEP_FRACTIONS",
    "TEXTURE_DIR",
    "VIEW_SIDE",
    "mural",
    "mural_2d",
    "resolve_texture",
    "scene",
    "textures",
]

# Step sizes as fractions of the view's half-width, largest first (the original's four steps).
STEP_FRACTIONS = (1 / 2, 1 / 4, 1 / 8, 1 / 16)


class Mural(Closable, Snapshots, World):
    """Visual servoing on a wall: move the gaze of a camera head until the rewarded region is centred.

    One world for both tasks; ``axes=1`` is the paper's ``mural`` (pan only) and
    ``axes=2`` is ``mural_2d`` (pan and tilt).

    Geometry: the head is 10 m from the wall and sees a square of about 1 m, so the
    view is close to orthographic. For ``axes=1`` the view covers the full wall
    height and ``view`` of its width (the wall is 1 m high and 1/``view`` m wide);
    for ``axes=2`` the wall is 1/``view`` m on each side and the view covers
    ``view`` of it in both axes. The field of view is shrunk by the fraction of a
    percent needed for the perspective view to stay on the wall at every reachable
    gaze, and the gaze is clamped to the range that keeps it there. That geometry
    (gaze and joint angles, the fitted view, placing and servoing the head) is
    :class:`MuralPhysics`, ``self.physics``; the world holds what is observed, what is
    rewarded and the expert.

    Actions (``8 * axes``, :class:`~worlds.encoders.StepActions` order, pan axis
    first): move the gaze right (up) by 1/2, 1/4, 1/8, 1/16 of the view's
    half-width, then left (down) by the same. The action vector is decoded as the
    weighted sum of these steps (one-hot = one step, zeros = stay). The step taken
    is that times a factor drawn uniformly from [1 - step_noise, 1 + step_noise]
    per axis; with probability ``jump_fraction`` the gaze target instead jumps to a
    uniformly random reachable position. The servos' targets move to the new gaze
    and the physics runs ``substeps`` steps (0.1 s by default; the servos are
    critically damped and settle to within 1e-6 of the step in that time).

    Observation (``2 * n_pixels**2``): the camera frame, converted to grayscale and
    area-averaged to ``n_pixels`` x ``n_pixels`` superpixels (row-major, 1 = white),
    followed by their complements (:func:`~worlds.encoders.with_complements`).

    Reward (:meth:`reward_function`): 1 while the gaze is within the central
    ``reward_width`` of the wall (in each axis for ``axes=2``), else 0; minus
    ``energy_cost`` x (|step| / largest single step) summed over axes; clipped to [-1, 1].

    Defaults are the paper's task: ±10% step noise as in the original, no random
    jumps and no step cost (the jumps and the 0.1 step cost came with later BECCA
    versions; pass ``jump_fraction=0.1, energy_cost=0.1`` for them). The camera
    renders 64x64 pixels: at least 40x40 so that each of the 5x5 superpixels
    averages a real patch of pixels (about 13x13 here), and well inside the 1 ms
    step budget. The paper used 200x200, which costs about 2.5 times as much per
    step (over the budget; see docs/benchmarks.md) and gives the same 5x5 view to
    within 6/255 (mean 1/255).

    Args:
        axes: 1 (pan) or 2 (pan and tilt).
        texture: a named texture (``bar``, ``bars``, ``natural``, ``cross``; see
            :func:`textures`) or a path to a PNG; it is stretched over the wall.
            Default ``bar`` for 1 axis, ``cross`` for 2.
        resolution: camera image side in pixels, in [40, 200].
        n_pixels: superpixels per side of the pixelized view, in [2, 20].
        view: fraction of the wall width (and, for 2 axes, height) in view, in [0.2, 0.8].
        reward_width: width of the rewarded region, fraction of the wall, in [0.01, 0.5].
        step_noise: relative step-size noise, in [0, 0.5].
        jump_fraction: fraction of steps that jump to a random gaze, in [0, 1].
        energy_cost: reward charged for the largest single step, in [0, 1].
        substeps: physics steps (2 ms each in the default scene) per world step, in [1, 1000].
        model: path of an MJCF scene with the names of :data:`REQUIRED` (default: :func:`scene`).
        name: the world's name in messages and logs (default ``mural`` or ``mural_2d``);
            for worlds built on this one.
    """

    snapshot_attributes = ("_target",)
    snapshot_physics = True

    @accepts_renamed_options
    def __init__(
        self,
        *,
        axes: int = 1,
        texture: str | Path | None = None,
        resolution: int = 64,
        n_pixels: int = 5,
        view: float = 0.5,
        reward_width: float = 0.125,
        step_noise: float = 0.1,
        jump_fraction: float = 0.0,
        energy_cost: float = 0.0,
        substeps: int = 50,
        model: str | Path | None = None,
        name: str | None = None,
    ) -> None:
        name = name or ("mural" if axes == 1 else "mural_2d")
        if axes not in (1, 2):
            raise ValueError(
                f"mural option 'axes': got {axes!r}, expected 1 (pan) or 2 (pan and tilt)"
            )
        texture = (
            "bar" if texture is None and axes == 1 else "cross" if texture is None else texture
        )
        options = dict(
            texture=str(texture),
            resolution=check_option(name, "resolution", resolution, 40, 200, integer=True),
            n_pixels=check_option(name, "n_pixels", n_pixels, 2, 20, integer=True),
            view=check_option(name, "view", view, 0.2, 0.8),
            reward_width=check_option(name, "reward_width", reward_width, 0.01, 0.5),
            step_noise=check_option(name, "step_noise", step_noise, 0.0, 0.5),
            jump_fraction=check_option(name, "jump_fraction", jump_fraction, 0.0, 1.0),
            energy_cost=check_option(name, "energy_cost", energy_cost, 0.0, 1.0),
            substeps=check_option(name, "substeps", substeps, 1, 1000, integer=True),
            model=None if model is None else str(model),
        )
        super().__init__(**options)
        ensure_backend()  # before anything binds PyOpenGL to a platform
        self.name = name
        self.axes = axes
        self.n_pixels = options["n_pixels"]
        self.resolution = options["resolution"]
        self.step_noise = options["step_noise"]
        self.jump_fraction = options["jump_fraction"]
        self.energy_cost = options["energy_cost"]
        self.substeps = options["substeps"]
        self.n_observations = 2 * self.n_pixels**2
        self._actions = StepActions(STEP_FRACTIONS, n_axes=axes)
        self.n_actions = self._actions.n_actions
        self.texture = resolve_texture(texture)

        # The wall, in metres: the view is VIEW_SIDE square; the wall is 1/view times as
        # wide (and, for 2 axes, as high).
        view = options["view"]
        wall_size = np.array([VIEW_SIDE / view, VIEW_SIDE if axes == 1 else VIEW_SIDE / view])
        # Nominal view as a fraction of the wall in each axis, before fitting.
        nominal = np.array([view, 1.0 if axes == 1 else view])
        self.physics = MuralPhysics(
            self._build(options["model"], wall_size), axes, wall_size, nominal
        )
        # The physics' geometry, as the task uses it (and figures read it).
        self.model, self.data = self.physics.model, self.physics.data
        self.wall_size, self.distance = self.physics.wall_size, self.physics.distance
        self.gaze_low, self.gaze_high = self.physics.gaze_low, self.physics.gaze_high
        self.half_view = self.physics.half_view
        half_reward = options["reward_width"] / 2
        self.reward_band: tuple[float, float] | tuple[tuple[float, float], tuple[float, float]]
        band = (0.5 - half_reward, 0.5 + half_reward)
        self.reward_band = band if axes == 1 else (band, band)
        self._half_reward = half_reward

        self.timestep = self.substeps * float(self.model.opt.timestep)
        self._camera = parts.Eye(
            self.model, self.data, self.physics.camera_id, self.resolution, self.n_pixels
        )
        self._target = np.full(axes, 0.5)

    # Building ------------------------------------------------------------------------------------

    def _build(self, path: str | None, wall_size: np.ndarray):
        """Compile the scene (:func:`scene`, or the MJCF file ``path``) with this world's texture and ``wall_size``; errors name the file."""
        import mujoco

        if path is None:
            spec, what = parts.to_spec(scene()), "the scene of worlds.mural.scene()"
        else:
            what = f"MJCF file {path!r}"
            if not Path(path).is_file():
                raise ValueError(f"{what}: no such file")
            try:
                spec = mujoco.MjSpec.from_file(path)
            except ValueError as error:
                raise ValueError(f"{what} is malformed: {str(error).strip()}") from None
        missing = [
            f"{kind} {name!r}"
            for kind, names in REQUIRED.items()
            for name in names
            if getattr(spec, kind)(name) is None
        ]
        if missing:
            raise ValueError(f"{what} lacks what the mural world needs: {', '.join(missing)}")
        spec.texture("mural").file = str(self.texture)
        wall = spec.geom("wall")
        wall.size = [wall_size[0] / 2, wall_size[1] / 2, wall.size[2]]
        for key in ("offwidth", "offheight"):
            setattr(
                spec.visual.global_, key, max(getattr(spec.visual.global_, key), self.resolution)
            )
        if self.axes == 1:
            spec.delete(spec.actuator("tilt"))
            spec.delete(spec.joint("tilt"))
        try:
            model = spec.compile()
        except ValueError as error:
            raise ValueError(f"{what} does not compile: {str(error).strip()}") from None
        distance = float(
            model.geom_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")][0]
        )
        if distance <= 0:
            raise ValueError(
                f"{what}: the wall must be in front of the head (x > 0), got x = {distance}"
            )
        return model

    @property
    def joint_angles(self) -> np.ndarray:
        """(pan[, tilt]) in radians; positive pan looks right, positive tilt up."""
        return self.physics.joint_angles()

    @property
    def gaze(self) -> np.ndarray:
        """The gaze now, from the joint angles, wall units, shape (axes,)."""
        return self.physics.gaze()

    # Reward ---------------------------------------------------------------------------------------

    def reward_function(self, gaze_x, gaze_y=None) -> np.ndarray:
        """Reward for a gaze (before any step cost): 1 inside the rewarded band, 0 outside.

        ``gaze_x`` (and, for ``mural_2d``, ``gaze_y``) in wall units, scalars or
        arrays of the same shape; returns a float array of that shape. This is the
        function of Fig. 4a.
        """
        inside = np.abs(np.asarray(gaze_x, float) - 0.5) <= self._half_reward
        if self.axes == 2:
            if gaze_y is None:
                raise ValueError("mural_2d.reward_function needs gaze_y as well as gaze_x")
            inside &= np.abs(np.asarray(gaze_y, float) - 0.5) <= self._half_reward
        return inside.astype(float)

    # World interface ------------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Place the head, still, at a uniformly random reachable gaze and return the first observation."""
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self._place(self.rng.uniform(self.gaze_low, self.gaze_high))
        return self._observe()

    def look_at(self, gaze_x: float, gaze_y: float | None = None) -> np.ndarray:
        """Place the head, still, looking at a gaze (wall units, clamped to the reachable range); return the observation.

        For figures and tests: it moves the head directly, as :meth:`reset` does, not
        through an action. ``gaze_y`` is used by ``mural_2d`` only (default 0.5).
        """
        gaze = np.array([gaze_x, 0.5 if gaze_y is None else gaze_y], dtype=float)[: self.axes]
        if not np.isfinite(gaze).all():
            raise ValueError(f"{self.name}.look_at: gaze must be finite, got {gaze.tolist()}")
        self._place(np.clip(gaze, self.gaze_low, self.gaze_high))
        return self._observe()

    def _place(self, gaze: np.ndarray) -> None:
        self._target = gaze
        self.physics.look_at(gaze)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        step = self._actions.decode(action)
        moved = step * (1.0 + self.rng.uniform(-self.step_noise, self.step_noise, self.axes))
        if self.rng.random() < self.jump_fraction:
            self._target = self.rng.uniform(self.gaze_low, self.gaze_high)
        else:
            self._target = np.clip(
                self._target + moved * self.half_view, self.gaze_low, self.gaze_high
            )
        self.physics.servo_to(self._target)
        self.physics.step(self.substeps)
        observation = self._observe()
        gaze = self.gaze
        reward = (
            float(self.reward_function(*gaze))
            - self.energy_cost * float(np.abs(step).sum()) / STEP_FRACTIONS[0]
        )
        return observation, float(np.clip(reward, -1.0, 1.0))

    def _observe(self) -> np.ndarray:
        return self._camera.look()

    def expert_action(self) -> np.ndarray:
        """Servo to the centre of the rewarded region from the joint angles.

        Per axis, the wanted step (in half-view units) is the distance from the gaze
        to the wall centre; the expert issues the single command that best closes
        it, and stays still once the gaze is within the inner half of the band.
        Two-axis worlds correct the axis that is further off first.
        """
        error = (0.5 - self.gaze) / self.half_view
        if np.all(np.abs(0.5 - self.gaze) <= self._half_reward / 2):
            return np.zeros(self.n_actions)
        return self._actions.encode(error)

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The eye's position and rotation in the world frame (see ``World.camera_pose``)."""
        return self._camera.pose()

    def observation_names(self) -> list[str]:
        """``pixel[r,c]`` for the view's superpixels, then ``complement[r,c]``."""
        return self._camera.names()

    def pixel_view(self) -> np.ndarray:
        """The last pixelized view, (n_pixels, n_pixels) floats in [0, 1], row 0 at the top, 1 = white."""
        return self._camera.pixels.copy()

    def render(self) -> np.ndarray:
        """The last camera frame before pixelization: uint8 RGB, (resolution, resolution, 3)."""
        return self._camera.frame.copy()

    def state(self) -> dict[str, Any]:
        """Joint angles (radians) and gaze (wall units) of the head now."""
        angles, gaze = self.joint_angles, self.gaze
        state = {"pan": float(angles[0]), "gaze_x": float(gaze[0])}
        if self.axes == 2:
            state.update(tilt=float(angles[1]), gaze_y=float(gaze[1]))
        return state

    def close(self) -> None:
        camera = getattr(self, "_camera", None)
        if camera is not None:
            camera.close()


@register(
    "mural",
    "the paper's mural task in MuJoCo: pan a camera head to centre a black bar (50 sensors, 8 actions)",
)
def mural(
    *,
    texture: str | Path | None = "bar",
    resolution: int = 64,
    n_pixels: int = 5,
    view: float = 0.5,
    reward_width: float = 0.125,
    step_noise: float = 0.1,
    jump_fraction: float = 0.0,
    energy_cost: float = 0.0,
    substeps: int = 50,
    model: str | Path | None = None,
) -> Mural:
    """The paper's visual-tracking task (Fig. 4): see :class:`Mural` with ``axes=1``."""
    options = dict(locals())
    return Mural(axes=1, name="mural", **options)


@register(
    "mural_2d",
    "the mural task with pan and tilt: centre a black cross in both axes (50 sensors, 16 actions)",
)
def mural_2d(
    *,
    texture: str | Path | None = "cross",
    resolution: int = 64,
    n_pixels: int = 5,
    view: float = 0.5,
    reward_width: float = 0.125,
    step_noise: float = 0.1,
    jump_fraction: float = 0.0,
    energy_cost: float = 0.0,
    substeps: int = 50,
    model: str | Path | None = None,
) -> Mural:
    """Pan and tilt over a square wall: see :class:`Mural` with ``axes=2``."""
    options = dict(locals())
    return Mural(axes=2, name="mural_2d", **options)
