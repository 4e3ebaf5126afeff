"""arm_camera: the reach arm carries a camera at its fingertip and must centre a patch in view.

The arm of :mod:`worlds.arm` (:func:`worlds.parts.planar_arm`, in the scene of
:func:`scene`), its base raised to 0.5 m, with both joints limited to [-60, 60]
degrees, carries a camera (``eye``, vertical field of view 60 degrees) at its
fingertip looking along the forearm. In front of it
is a light checkered wall (its face the plane x = 0.6 m) with a black square patch of
side ``patch_size`` at the camera's height; every ``target_period`` steps the patch
jumps to a new random place on the wall, y in [-0.4, 0.4] m. Grey walls and floor fill
the other directions. Vision and body together: where the patch appears depends on
both joints and on the parallax of the moving camera.

Actions: as in reach, signed steps of ``magnitudes`` radians on each joint's held
command (:class:`worlds.encoders.StepActions`).

Observation, in [0, 1], in this order:

- the eye's view rendered at ``resolution`` x ``resolution`` pixels, pixelized to
  ``n_pixels`` x ``n_pixels`` superpixels (:func:`worlds.encoders.pixelize`) and followed
  by the complements (:func:`worlds.encoders.with_complements`): 2 * n_pixels**2 elements;
- the shoulder and elbow angles, scaled from [-60, 60] degrees to [0, 1] and encoded by
  ``PopulationCode(0, 1, bins)``: 2 * bins elements.

Reward, in [-1, 1]: 1 when the patch centre is within ``tolerance`` degrees of the
optical axis (horizontally), else ``shaping * max(0, 1 - (|angle| - tolerance) / 30)``
(falling to 0 as the patch centre leaves the view); minus the energy cost
``energy_cost * sum(|steps|) / max(magnitudes)``.

The expert points the whole arm at the patch: shoulder at the patch's bearing from the
shoulder, elbow straight, so the optical axis passes through the patch centre.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from worlds import parts, register
from worlds.arm import ArmWorld
from worlds.options import accepts_renamed_options, check_option

# Where the patch can be: its centre slides along the wall's face in y, metres.
PATCH_Y = (-0.4, 0.4)
WALL_X = 0.6
# Both joints turn through [-60, 60] degrees.
JOINT_LIMIT = math.radians(60)


def scene():
    """The arm_camera scene (:mod:`worlds.parts`): the raised arm with its eye, in a grey room with one checkered wall.

    As plain MJCF: ``assets/scenes/arm_camera.xml`` (``scripts/export_scenes.py``).

    The checkered wall's face is the plane x = 0.6 m (1.6 m wide, 1 m high); grey side
    walls, back wall and floor fill every other direction the camera can turn to; the
    camera ``overview`` looks over the arm from behind. The patch is a mocap body
    ``target`` with a black box geom ``patch`` (0.2 m square, which :class:`ArmCamera`
    sets to its ``patch_size``) the world slides along the wall at the camera's height.
    """
    root = parts.scene(
        "arm_camera", timestep=0.01, gravity=False, contact=False, headlight=(0.5, 0.4)
    )
    parts.light(root, "top", pos=(0, 0, 2), direction=(0, 0, -1), diffuse=0.4)
    root.worldbody.add(
        "camera", name="overview", pos=(-0.55, 0, 1.15), xyaxes=(0, -1, 0, 0.7, 0, 0.95), fovy=60
    )
    grey = parts.material(root, "grey", rgba=(0.45, 0.45, 0.45, 1), matte=True)
    parts.floor(root, half_size=1, grid=0.25, material=grey)
    checker = parts.material(
        root,
        "wall",
        checker=((0.95, 0.95, 0.92), (0.8, 0.82, 0.85)),
        texrepeat=(12, 10),
        matte=True,
    )
    parts.textured_wall(
        root, distance=WALL_X, width=1.6, height=1.0, z=0.5, thickness=0.04, material=checker
    )
    for name, pos, size in (
        ("wall_left", (0, 0.82, 0.5), (0.6, 0.02, 0.5)),
        ("wall_right", (0, -0.82, 0.5), (0.6, 0.02, 0.5)),
        ("wall_back", (-0.62, 0, 0.5), (0.02, 0.8, 0.5)),
    ):
        root.worldbody.add(
            "geom", name=name, type="box", pos=pos, size=size, material=grey, **parts.VISUAL_ONLY
        )
    limits = (-JOINT_LIMIT, JOINT_LIMIT)
    parts.planar_arm(
        root,
        height=0.5,
        base_top=0.49,
        shoulder_range=limits,
        elbow_range=limits,
        tip_rgba=(0.1, 0.1, 0.3, 1),
        eye_fovy=60,
    )
    parts.target_marker(
        root,
        pos=(WALL_X - 0.005, 0, 0.5),
        type="box",
        size=(0.005, 0.1, 0.1),
        rgba=(0.02, 0.02, 0.02, 1),
        geom="patch",
        matte=True,
    )
    return root


@register(
    "arm_camera",
    "arm with a fingertip camera centres a marked patch of a textured wall in its 5x5 view",
)
class ArmCamera(ArmWorld):
    """The arm_camera world; see the module docstring for observations, actions and reward.

    Options (validated; the error names the allowed range):
        patch_size: side of the black patch, metres, [0.05, 0.5].
        tolerance: half-width of the rewarded region around the optical axis, degrees, [0.5, 30].
        n_pixels: superpixels per side of the observed view, [2, 16].
        resolution: side of the rendered eye image, pixels, [n_pixels, 128].
        target_period, shaping, energy_cost, magnitudes, bins, substeps, render_size: as in
            :class:`worlds.reach.Reach` (render_size is the overview frame of :meth:`render`).
    """

    name = "arm_camera"
    render_camera = "overview"

    @accepts_renamed_options
    def __init__(
        self,
        *,
        patch_size: float = 0.2,
        tolerance: float = 6.0,
        n_pixels: int = 5,
        resolution: int = 20,
        target_period: int = 100,
        shaping: float = 0.5,
        energy_cost: float = 0.1,
        magnitudes: Sequence[float] = (0.05, 0.2),
        bins: int = 7,
        substeps: int = 5,
        render_size: int = 200,
    ) -> None:
        name = self.name
        patch_size = check_option(name, "patch_size", patch_size, 0.05, 0.5)
        tolerance = check_option(name, "tolerance", tolerance, 0.5, 30.0)
        n_pixels = check_option(name, "n_pixels", n_pixels, 2, 16, integer=True)
        resolution = check_option(name, "resolution", resolution, n_pixels, 128, integer=True)
        super().__init__(
            patch_size=patch_size,
            tolerance=tolerance,
            n_pixels=n_pixels,
            resolution=resolution,
            target_period=target_period,
            shaping=shaping,
            energy_cost=energy_cost,
            magnitudes=magnitudes,
            bins=bins,
            substeps=substeps,
            render_size=render_size,
        )
        import mujoco

        model = self.physics.model
        model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "patch"), 1:] = (
            patch_size / 2
        )
        self.tolerance = math.radians(tolerance)
        self.n_pixels = n_pixels
        self.half_fov = (
            math.radians(
                float(model.cam_fovy[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "eye")])
            )
            / 2
        )
        self._eye_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "eye")
        self._eye = parts.Eye(model, self.physics.data, self._eye_id, resolution, n_pixels)
        self.n_observations = 2 * n_pixels * n_pixels + 2 * self.bins

    def build_scene(self):
        return scene()

    def _new_target(self) -> None:
        self.physics.set_target(np.array([WALL_X - 0.005, self.rng.uniform(*PATCH_Y)]))

    def _observe(self) -> np.ndarray:
        return np.concatenate([self._eye.look(), self.code.encode(self._joint_fractions()).ravel()])

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The eye's position and rotation in the world frame (see ``World.camera_pose``)."""
        return self._eye.pose()

    def observation_names(self) -> list[str]:
        """``pixel[r,c]`` for the view's superpixels, then ``complement[r,c]``, then each joint's bins."""
        joints = [
            f"joint[{j}].bin[{k}]" for j in range(2) for k in range(self.bins)
        ]  # shoulder, elbow
        return self._eye.names() + joints

    def pixel_view(self) -> np.ndarray:
        """The last observed view, (n_pixels, n_pixels) floats in [0, 1], row 0 at the top."""
        return self._eye.pixels.copy()

    def patch_angle(self) -> float:
        """Horizontal angle from the eye's optical axis to the patch centre, radians (positive: to the left)."""
        data = self.physics.data
        axes = data.cam_xmat[self._eye_id].reshape(
            3, 3
        )  # columns: camera x (right), y (up), z (backward)
        offset = self.physics.target_position() - data.cam_xpos[self._eye_id]
        return math.atan2(-float(offset @ axes[:, 0]), -float(offset @ axes[:, 2]))

    def _reward(self) -> float:
        angle = abs(self.patch_angle())
        if angle <= self.tolerance:
            return 1.0
        return self.shaping * max(0.0, 1.0 - (angle - self.tolerance) / self.half_fov)

    def expert_action(self) -> np.ndarray:
        origin = self.physics.origin
        target = self.physics.target()
        bearing = math.atan2(target[1] - origin[1], target[0] - origin[0])
        angles = np.clip([bearing, 0.0], self.physics.ranges[:, 0], self.physics.ranges[:, 1])
        return self._expert_toward(angles)

    def state(self) -> dict[str, Any]:
        return {**super().state(), "patch_angle": round(math.degrees(self.patch_angle()), 3)}

    def close(self) -> None:
        super().close()
        if getattr(self, "_eye", None) is not None:
            self._eye.close()
            self._eye = None
