"""The mural's physics: its scene (a pan-tilt camera head facing a textured wall, made of
:mod:`worlds.parts`) and :class:`MuralPhysics`, the compiled scene with the quantities of its
geometry named (the gaze on the wall, the joint angles, the view's corners).

Units: the *gaze* is where the camera's optical axis meets the wall, in wall units:
``gaze_x`` is the fraction of the wall width from its left edge (0 to 1) and ``gaze_y`` the
fraction of the wall height from its bottom edge; lengths in metres, angles in radians.
"""

from __future__ import annotations

import numpy as np

from worlds import parts
from worlds.textures import TEXTURE_DIR

# Side of the (square) view on the wall at zero pan and tilt, metres; the wall is sized around it.
VIEW_SIDE = 1.0
# What the world needs to find in an MJCF scene.
REQUIRED = {
    "texture": ["mural"],
    "geom": ["wall"],
    "camera": ["eye"],
    "joint": ["pan", "tilt"],
    "actuator": ["pan", "tilt"],
}


def scene():
    """The mural scene, a ``dm_control.mjcf.RootElement`` made of :mod:`worlds.parts`.

    As plain MJCF: ``assets/scenes/mural.xml`` (``scripts/export_scenes.py``).

    The head sits at the origin looking along +x; the wall (geom ``wall``, texture and
    material ``mural``, 2 m x 1 m, textured with ``bar``) is a plane 10 m away facing
    it, so the camera's narrow field of view (about 5.7 degrees for a 1 m view) sees
    the wall almost orthographically. :class:`Mural` sets the texture file, the wall
    size, the camera's field of view and the offscreen size from its options, and the
    one-axis world deletes the tilt joint and its servo. Lighting: one directional
    light, no headlight, matte wall, so a white texel renders as 255 and a black one
    as 0. The clipping planes (0.1 m to 30 m) follow from the extent of 10 m.
    """
    root = parts.scene(
        "mural",
        timestep=0.002,
        headlight=None,
        znear=0.01,
        zfar=3,
        extent=10,
        center=(5, 0, 0),
        offscreen=200,
    )
    parts.light(
        root, "sun", pos=(0, 0, 5), direction=(1, 0, 0), ambient=0.2, diffuse=0.8, specular=0
    )
    wall = parts.material(root, "mural", file=TEXTURE_DIR / "bar.png", texrepeat=(1, 1), matte=True)
    parts.textured_wall(root, distance=10, width=2, height=1, material=wall)
    parts.pan_tilt_head(root, fovy=5.72)
    return root


class MuralPhysics:
    """The camera head facing the wall, with the quantities of its geometry named.

    Wraps the compiled ``mujoco.MjModel`` of a mural scene and its ``MjData``: hinges
    ``pan`` (and ``tilt`` for two axes) driven by position servos of the same names, a
    camera ``eye`` and a wall geom ``wall`` at ``distance`` metres along +x. The *gaze*
    (:meth:`gaze`) is where the camera's optical axis meets the wall, in wall units
    (fractions of the wall's width and height from its left and bottom edges).

    On construction the camera's field of view is fitted (:meth:`fit_view`) so that the
    whole view stays on the wall for every gaze in [``gaze_low``, ``gaze_high``].

    Attributes:
        model, data: the MuJoCo model and data.
        axes: 1 (pan) or 2 (pan and tilt).
        wall_size: (width, height) of the wall, metres.
        distance: from the head to the wall, metres.
        tan_half_fov: tan of half the camera's (square) field of view.
        gaze_low, gaze_high: the reachable gaze per axis, wall units, shape (axes,).
        half_view: half the view's extent on the wall per axis, wall units, shape (axes,).
        camera_id: MuJoCo id of the camera ``eye``.
    """

    def __init__(self, model, axes: int, wall_size: np.ndarray, nominal: np.ndarray) -> None:
        import mujoco

        self._mujoco = mujoco
        self.model = model
        self.axes = axes
        self.wall_size = wall_size
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "eye")
        joints = ["pan"] if axes == 1 else ["pan", "tilt"]
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
        self._qpos = np.array([model.jnt_qposadr[j] for j in ids])
        self._ctrl = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j) for j in joints]
        )
        self.distance = float(
            model.geom_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall")][0]
        )
        self.tan_half_fov, self.gaze_low, self.gaze_high = self.fit_view(nominal)
        model.cam_fovy[self.camera_id] = np.degrees(2 * np.arctan(self.tan_half_fov))
        # A step of 1 (half-view units) moves the gaze this far, wall units per axis.
        self.half_view = self.tan_half_fov * self.distance / self.wall_size[:axes]
        self.data = mujoco.MjData(model)

    def corners(self, pan: float, tilt: float, tan_half_fov: float) -> np.ndarray:
        """Wall coordinates (wall units, shape (4, 2)) of the four image corners at the given joint angles."""
        cp, sp, ct, st = np.cos(pan), np.sin(pan), np.cos(tilt), np.sin(tilt)
        forward = np.array([ct * cp, -ct * sp, st])
        right = np.array([-sp, -cp, 0.0])
        up = np.array([-st * cp, st * sp, ct])
        signs = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]], float) * tan_half_fov
        rays = forward + signs[:, :1] * right + signs[:, 1:] * up
        hits = rays * (self.distance / rays[:, :1])
        return 0.5 + np.column_stack([-hits[:, 1], hits[:, 2]]) / self.wall_size

    def fit_view(self, nominal: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """The field of view (tan of half its angle) and the gaze range that keep the whole view on the wall.

        ``nominal`` is the view as a fraction of the wall in each axis. The gaze may
        range over [nominal / 2, 1 - nominal / 2] of the wall in each axis; the field of
        view starts at the nominal view and is shrunk (by bisection, typically by under
        1%) until the image corners stay on the wall at every extreme of that range.
        """
        low = nominal / 2
        high = 1 - low
        if self.axes == 1:
            low, high = low[:1], high[:1]
        nominal_tan = nominal[0] * self.wall_size[0] / (2 * self.distance)

        def fits(scale: float) -> bool:
            tan = nominal_tan * scale
            for gaze in np.array(np.meshgrid(*zip(low, high))).reshape(self.axes, -1).T:
                corners = self.corners(*self.angles(gaze), tan)
                if corners.min() < 0 or corners.max() > 1:
                    return False
            return True

        lo, hi = 0.5, 1.0
        if fits(hi):
            lo = hi
        for _ in range(40):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        return nominal_tan * lo, low, high

    def angles(self, gaze: np.ndarray) -> tuple[float, float]:
        """(pan, tilt) in radians that put the optical axis on ``gaze`` (wall units); tilt is 0 for one axis."""
        offset = (np.asarray(gaze, float) - 0.5) * self.wall_size[: len(gaze)]
        pan = float(np.arctan(offset[0] / self.distance))
        tilt = float(np.arctan(offset[1] * np.cos(pan) / self.distance)) if len(gaze) > 1 else 0.0
        return pan, tilt

    def gaze_of(self, pan: float, tilt: float = 0.0) -> np.ndarray:
        """Where the optical axis meets the wall at joint angles (pan, tilt), wall units, shape (axes,)."""
        gaze = (
            0.5
            + np.array([self.distance * np.tan(pan), self.distance * np.tan(tilt) / np.cos(pan)])
            / self.wall_size
        )
        return gaze[: self.axes]

    def joint_angles(self) -> np.ndarray:
        """(pan[, tilt]) in radians; positive pan looks right, positive tilt up."""
        return self.data.qpos[self._qpos].copy()

    def gaze(self) -> np.ndarray:
        """The gaze now, from the joint angles, wall units, shape (axes,)."""
        return self.gaze_of(*self.joint_angles())

    def look_at(self, gaze: np.ndarray) -> None:
        """Place the head at rest with its optical axis on ``gaze`` (wall units), the servos holding it."""
        self._mujoco.mj_resetData(self.model, self.data)
        angles = np.array(self.angles(gaze))[: self.axes]
        self.data.qpos[self._qpos] = angles
        self.data.ctrl[self._ctrl] = angles
        self._mujoco.mj_forward(self.model, self.data)

    def servo_to(self, gaze: np.ndarray) -> None:
        """Set the servos' targets to the joint angles of ``gaze`` (wall units)."""
        self.data.ctrl[self._ctrl] = np.array(self.angles(gaze))[: self.axes]

    def step(self, substeps: int) -> None:
        """Advance the physics by ``substeps`` MuJoCo steps."""
        self._mujoco.mj_step(self.model, self.data, nstep=substeps)
