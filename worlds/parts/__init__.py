"""Scene parts for MuJoCo worlds, built with dm_control's PyMJCF: a world's scene is a composition of these.

Each part adds its elements to a scene (a ``dm_control.mjcf.RootElement`` made by
:func:`scene`) and returns what it made, so a world's scene reads as a list of parts::

    root = parts.scene("tracking", timestep=0.002, headlight=None)
    parts.light(root, pos=(0, 0, 5), direction=(1, 0, 0))
    parts.textured_wall(root, distance=2.0, width=2.4, height=1.6, material=parts.material(root, "wall", rgba=(1, 1, 1, 1), matte=True))
    parts.target_marker(root, type="cylinder", size=(0.05, 0.002), rgba=(0, 0, 0, 1), pos=(1.99, 0, 0), euler=(0, 1.5708, 0))
    parts.pan_tilt_head(root, fovy=40)
    model = parts.compile_model(root)        # a mujoco.MjModel

The parts:

- :func:`scene`: an empty scene with the fast offscreen-rendering settings every
  world rendered each step needs (no shadow map, no multisampling: ~0.2 ms a small
  frame on software OpenGL instead of ~30 ms), radians, the implicit-fast integrator.
- :func:`light`: a directional light that casts no shadow.
- :func:`floor`: a ground plane with a coarse render grid.
- :func:`material`: a named material, plain, checkered or textured from a PNG.
- :func:`textured_wall`: a wall facing the origin across the x axis.
- :func:`target_marker`: a mocap body the world moves (a disc, a patch, a ball).
- :func:`pan_tilt_head`: a camera head on pan and tilt hinges with critically damped servos.
- :func:`planar_arm`: a two-link arm in the horizontal plane with position servos,
  a fingertip site and optionally a camera looking along the forearm.
- :class:`Eye`: at run time, a camera of the compiled scene as an observation
  (rendered, pixelized, with complements).

Conventions: lengths in metres, angles in radians (MuJoCo's ``fovy`` stays in
degrees), every geom visual only (``contype = conaffinity = 0``). Names are flat,
as listed in each part's docstring, so a world finds its joints, cameras and
bodies with ``mujoco.mj_name2id``. PyMJCF runs only while a world is built;
:func:`compile_model` hands the world a plain ``mujoco.MjModel``, so a step costs
what it would with a hand-written MJCF file. :func:`to_xml` and :func:`export`
write the scene as a clean MJCF file (what ``becca new-world`` starts a world from).

The parts live in modules by kind: :mod:`~worlds.parts.scene` (the scene, its light and the
way to MuJoCo), :mod:`~worlds.parts.materials`, :mod:`~worlds.parts.bodies` (floor, wall,
target), :mod:`~worlds.parts.joints` (head, arm) and :mod:`~worlds.parts.cameras` (the eye);
they are all named here, as ``parts.<name>``.
"""

from .bodies import floor, target_marker, textured_wall
from .cameras import Eye
from .joints import Arm, Head, pan_tilt_head, planar_arm
from .materials import material
from .scene import (
    EXPORT_PRECISION,
    VISUAL_ONLY,
    compile_model,
    export,
    light,
    scene,
    to_spec,
    to_xml,
)

__all__ = [
    "scene",
    "light",
    "floor",
    "material",
    "textured_wall",
    "target_marker",
    "pan_tilt_head",
    "planar_arm",
    "Head",
    "Arm",
    "Eye",
    "to_xml",
    "compile_model",
    "to_spec",
    "export",
    "EXPORT_PRECISION",
    "VISUAL_ONLY",
]
