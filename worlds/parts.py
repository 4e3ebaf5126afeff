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
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from worlds.encoders import pixelize, with_complements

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
]

# Digits of the floats in an exported MJCF file: short enough that computed values such
# as 2e-3 * 200**2 read "80". Compiling uses 17 digits, every bit of the value.
EXPORT_PRECISION = 12
# What a geom of a part never does: collide (the worlds' scenes are kinematic or servoed).
VISUAL_ONLY = {"contype": 0, "conaffinity": 0}


def _mjcf():
    """``dm_control.mjcf``, imported after the offscreen GL backend is chosen (dm_control picks one on import,
    and left to itself tries GLFW, which warns on a machine without a display)."""
    from worlds.render import ensure_backend

    try:
        ensure_backend()
    except RuntimeError:
        pass  # building a scene needs no OpenGL; a world that renders reports the missing backend itself
    from dm_control import mjcf

    return mjcf


def _given(**attributes: Any) -> dict[str, Any]:
    """The attributes that were given (not None), for PyMJCF calls that should keep MuJoCo's defaults otherwise."""
    return {key: value for key, value in attributes.items() if value is not None}


def scene(
    model: str,
    *,
    timestep: float = 0.002,
    gravity: bool = True,
    contact: bool = True,
    headlight: tuple[float, float] | None = (0.4, 0.6),
    znear: float = 0.01,
    zfar: float | None = None,
    extent: float | None = None,
    center: Sequence[float] | None = None,
    offscreen: int | None = None,
):
    """An empty scene (``mjcf.RootElement``) with the fast rendering settings.

    Args:
        model: the model's name.
        timestep: physics step, seconds (> 0).
        gravity, contact: False switches the physics feature off.
        headlight: (ambient, diffuse) intensity of the light at the viewer, each in
            [0, 1], or None for no headlight (scenes lit only by :func:`light`).
        znear, zfar: clipping planes as fractions of the model's extent (MuJoCo's
            ``<map znear zfar>``); zfar None keeps MuJoCo's default.
        extent, center: the model's ``<statistic>`` size (metres) and centre, which
            scale the clipping planes; None lets MuJoCo compute them.
        offscreen: side of the offscreen buffer in pixels (``<global offwidth
            offheight>``); None keeps MuJoCo's 640x480. Cameras render at most this size.
    """
    if not timestep > 0:
        raise ValueError(f"parts.scene: timestep must be > 0 seconds, got {timestep!r}")
    root = _mjcf().RootElement(model=model)
    root.compiler.angle = "radian"
    root.option.timestep = timestep
    root.option.integrator = "implicitfast"
    if not (gravity and contact):
        root.option.flag.set_attributes(
            **_given(gravity=None if gravity else "disable", contact=None if contact else "disable")
        )
    if extent is not None or center is not None:
        root.statistic.set_attributes(**_given(extent=extent, center=center))
    root.visual.quality.set_attributes(shadowsize=0, offsamples=0)
    if offscreen is not None:
        getattr(root.visual, "global").set_attributes(offwidth=offscreen, offheight=offscreen)
    if headlight is None:
        root.visual.headlight.set_attributes(
            active=0, ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0)
        )
    else:
        ambient, diffuse = headlight
        root.visual.headlight.set_attributes(
            ambient=(ambient,) * 3, diffuse=(diffuse,) * 3, specular=(0, 0, 0)
        )
    root.visual.map.set_attributes(**_given(znear=znear, zfar=zfar))
    return root


def light(
    root,
    name: str = "light",
    *,
    pos: Sequence[float],
    direction: Sequence[float],
    diffuse: float | None = None,
    ambient: float | None = None,
    specular: float | None = None,
):
    """A directional light at ``pos`` shining along ``direction``, casting no shadow (a shadow map costs ~30 ms a frame).

    ``diffuse``, ``ambient``, ``specular``: grey intensities in [0, 1]; None keeps MuJoCo's default.
    """
    colours = {
        key: (value,) * 3
        for key, value in _given(diffuse=diffuse, ambient=ambient, specular=specular).items()
    }
    return root.worldbody.add(
        "light", name=name, directional=True, pos=pos, dir=direction, castshadow=False, **colours
    )


def material(
    root,
    name: str,
    *,
    rgba: Sequence[float] | None = None,
    checker: tuple[Sequence[float], Sequence[float]] | None = None,
    file: str | Path | None = None,
    texrepeat: Sequence[float] | None = None,
    matte: bool = False,
):
    """A material named ``name``: plain ``rgba``, or a 64x64 ``checker`` of two RGB colours, or the PNG ``file``.

    A textured material gets a texture of the same name. ``texrepeat``: how many times
    the texture repeats across a surface (u, v). ``matte``: no specular highlight, so a
    white texel renders as the light's full intensity and nothing shines.
    """
    if checker is not None and file is not None:
        raise ValueError(f"parts.material {name!r}: give a checker or a file, not both")
    texture = None
    if checker is not None:
        texture = root.asset.add(
            "texture",
            name=name,
            type="2d",
            builtin="checker",
            rgb1=checker[0],
            rgb2=checker[1],
            width=64,
            height=64,
        )
    elif file is not None:
        path = Path(file)
        if not path.is_file():
            raise ValueError(f"parts.material {name!r}: texture file {str(path)!r} does not exist")
        texture = root.asset.add("texture", name=name, type="2d", file=str(path))
    finish = {"specular": 0, "shininess": 0, "reflectance": 0} if matte else {}
    return root.asset.add(
        "material", name=name, **_given(texture=texture, texrepeat=texrepeat, rgba=rgba), **finish
    )


def floor(root, name: str = "floor", *, half_size: float, material, grid: float | None = None):
    """A ground plane, ``2 * half_size`` metres square, at z = 0.

    ``grid``: spacing of the plane's render grid, metres; a fine grid (0.01) costs about
    0.3 ms a frame, so keep it at a tenth of the plane or coarser (default: a quarter of ``half_size``).
    """
    grid = half_size / 4 if grid is None else grid
    return root.worldbody.add(
        "geom",
        name=name,
        type="plane",
        size=(half_size, half_size, grid),
        material=material,
        **VISUAL_ONLY,
    )


def textured_wall(
    root,
    name: str = "wall",
    *,
    distance: float,
    width: float,
    height: float,
    material,
    z: float = 0.0,
    thickness: float = 0.0,
    grid: float = 0.1,
):
    """A wall ``width`` x ``height`` metres whose face is the plane x = ``distance``, facing the origin, centred at height ``z``.

    ``thickness`` 0 makes it a plane (seen from the front only; its texture spans the
    face once per ``texrepeat``); a positive thickness makes it a box behind the face.
    On a plane the texture's right is -y (the viewer's right when looking along +x)
    and its up is +z. ``grid``: a plane's render-grid spacing, metres.
    """
    if not (distance > 0 and width > 0 and height > 0 and thickness >= 0):
        raise ValueError(
            f"parts.textured_wall {name!r}: need distance, width, height > 0 and thickness >= 0 metres, "
            f"got {distance}, {width}, {height}, {thickness}"
        )
    if thickness == 0:
        return root.worldbody.add(
            "geom",
            name=name,
            type="plane",
            pos=(distance, 0, z),
            xyaxes=(0, -1, 0, 0, 0, 1),
            size=(width / 2, height / 2, grid),
            material=material,
            **VISUAL_ONLY,
        )
    return root.worldbody.add(
        "geom",
        name=name,
        type="box",
        pos=(distance + thickness / 2, 0, z),
        size=(thickness / 2, width / 2, height / 2),
        material=material,
        **VISUAL_ONLY,
    )


def target_marker(
    root,
    name: str = "target",
    *,
    pos: Sequence[float],
    type: str = "sphere",
    size: Sequence[float],
    rgba: Sequence[float],
    geom: str | None = None,
    matte: bool = False,
    **orientation: Any,
):
    """A marker the world moves: a mocap body ``name`` at ``pos`` holding one geom (named ``geom``, default ``name``).

    ``type`` and ``size`` are MuJoCo's geom type and size (e.g. ``"cylinder"``,
    (radius, half-height)); ``rgba`` its colour through a material named ``name``;
    ``orientation``: ``quat``, ``euler``, ``xyaxes`` or ``zaxis`` of the body.
    Move it with ``data.mocap_pos[model.body_mocapid[body_id]]`` followed by
    ``mujoco.mj_kinematics`` (or a physics step).
    """
    body = root.worldbody.add("body", name=name, mocap=True, pos=pos, **orientation)
    body.add(
        "geom",
        name=geom or name,
        type=type,
        size=size,
        material=material(root, name, rgba=rgba, matte=matte),
        **VISUAL_ONLY,
    )
    return body


@dataclass
class Head:
    """What :func:`pan_tilt_head` made (PyMJCF elements)."""

    pan: Any
    tilt: Any
    camera: Any


def pan_tilt_head(
    root,
    *,
    fovy: float,
    pan_range: float = 0.3,
    tilt_range: float = 0.3,
    frequency: float = 200.0,
    link_inertia: float = 1e-3,
    link_mass: float = 0.2,
) -> Head:
    """A camera head at the origin looking along +x, turned by a pan hinge and a tilt hinge.

    Names: bodies ``pan_link`` and ``tilt_link``, hinges and position servos ``pan``
    (positive turns the view right, towards -y) and ``tilt`` (positive turns it up),
    a box geom ``head`` and the camera ``eye`` (vertical field of view ``fovy``
    degrees, image up = +z at zero tilt).

    The servos are critically damped at natural frequency ``frequency`` (rad/s) on the
    inertia each hinge turns (both links, ``link_inertia`` kg m^2 each, for pan; one for
    tilt): kp = I w^2, kv = 2 I w, so at 200 rad/s a step settles to within 1e-6 of
    its size in 0.1 s. Joint ranges: +-``pan_range`` and +-``tilt_range`` radians.
    """
    inertia = {"pos": (0, 0, 0), "mass": link_mass, "diaginertia": (link_inertia,) * 3}
    pan_link = root.worldbody.add("body", name="pan_link")
    pan = pan_link.add(
        "joint",
        name="pan",
        type="hinge",
        axis=(0, 0, -1),
        range=(-pan_range, pan_range),
        limited=True,
    )
    pan_link.add("inertial", **inertia)
    tilt_link = pan_link.add("body", name="tilt_link")
    tilt = tilt_link.add(
        "joint",
        name="tilt",
        type="hinge",
        axis=(0, -1, 0),
        range=(-tilt_range, tilt_range),
        limited=True,
    )
    tilt_link.add("inertial", **inertia)
    tilt_link.add(
        "geom",
        name="head",
        type="box",
        size=(0.04, 0.05, 0.04),
        pos=(-0.06, 0, 0),
        rgba=(0.3, 0.3, 0.35, 1),
        mass=0,
        **VISUAL_ONLY,
    )
    camera = tilt_link.add(
        "camera", name="eye", pos=(0, 0, 0), xyaxes=(0, -1, 0, 0, 0, 1), fovy=fovy
    )
    for joint, turned in ((pan, 2 * link_inertia), (tilt, link_inertia)):
        root.actuator.add(
            "position",
            name=joint.name,
            joint=joint,
            kp=turned * frequency**2,
            kv=2 * turned * frequency,
        )
    return Head(pan=pan, tilt=tilt, camera=camera)


@dataclass
class Arm:
    """What :func:`planar_arm` made (PyMJCF elements); ``eye`` is None without a camera."""

    shoulder: Any
    elbow: Any
    fingertip: Any
    eye: Any = None


def planar_arm(
    root,
    *,
    height: float,
    shoulder_range: tuple[float, float] = (-np.pi, np.pi),
    elbow_range: tuple[float, float] = (-np.radians(160), np.radians(160)),
    lengths: tuple[float, float] = (0.12, 0.12),
    base_top: float | None = None,
    tip_rgba: Sequence[float] = (0.9, 0.4, 0.2, 1),
    eye_fovy: float | None = None,
    kp: float = 3.0,
) -> Arm:
    """A two-link arm turning in the horizontal plane about a shoulder at (0, 0, ``height``).

    Names: bodies ``upper_arm`` and ``forearm``, hinges (about z) and position servos
    ``shoulder`` and ``elbow``, capsule geoms of the same names as the bodies, the
    site ``fingertip`` at the end of the forearm, a base cylinder ``base`` from the
    floor up to ``base_top`` (default: the shoulder), and with ``eye_fovy`` a camera
    ``eye`` just past the fingertip looking along the forearm (image up = +z).

    Links are ``lengths`` metres (upper arm, forearm), 1 cm in radius; joint ranges
    and the servos' command ranges are ``shoulder_range`` and ``elbow_range`` radians.
    The servos have stiffness ``kp`` N m/rad and are critically damped (MuJoCo's
    ``dampratio`` 1); the hinges have 0.002 N m s/rad damping and 0.001 kg m^2 armature.
    """
    upper, fore = lengths
    hinge = {
        "type": "hinge",
        "axis": (0, 0, 1),
        "damping": 0.002,
        "armature": 0.001,
        "limited": True,
    }
    link = material(root, "arm_link", rgba=(0.75, 0.55, 0.3, 1))
    root.worldbody.add(
        "geom",
        name="base",
        type="cylinder",
        fromto=(0, 0, 0, 0, 0, height if base_top is None else base_top),
        size=(0.015,),
        material=material(root, "arm_base", rgba=(0.3, 0.5, 0.7, 1)),
        **VISUAL_ONLY,
    )
    upper_arm = root.worldbody.add("body", name="upper_arm", pos=(0, 0, height))
    shoulder = upper_arm.add("joint", name="shoulder", range=shoulder_range, **hinge)
    upper_arm.add(
        "geom",
        name="upper_arm",
        type="capsule",
        fromto=(0, 0, 0, upper, 0, 0),
        size=(0.01,),
        material=link,
        **VISUAL_ONLY,
    )
    forearm = upper_arm.add("body", name="forearm", pos=(upper, 0, 0))
    elbow = forearm.add("joint", name="elbow", range=elbow_range, **hinge)
    forearm.add(
        "geom",
        name="forearm",
        type="capsule",
        fromto=(0, 0, 0, fore, 0, 0),
        size=(0.01,),
        material=link,
        **VISUAL_ONLY,
    )
    fingertip = forearm.add(
        "site",
        name="fingertip",
        pos=(fore, 0, 0),
        type="sphere",
        size=(0.012,),
        material=material(root, "arm_tip", rgba=tip_rgba),
    )
    eye = None
    if eye_fovy is not None:
        eye = forearm.add(
            "camera",
            name="eye",
            pos=(fore + 0.005, 0, 0),
            xyaxes=(0, -1, 0, 0, 0, 1),
            fovy=eye_fovy,
        )
    for joint, limits in ((shoulder, shoulder_range), (elbow, elbow_range)):
        root.actuator.add(
            "position",
            name=joint.name,
            joint=joint,
            kp=kp,
            dampratio=1,
            ctrllimited=True,
            ctrlrange=limits,
        )
    return Arm(shoulder=shoulder, elbow=elbow, fingertip=fingertip, eye=eye)


# A camera part at run time --------------------------------------------------------------------------


class Eye:
    """A scene's camera as an observation: the runtime half of a camera part (a head's or an arm's ``eye``).

    Each :meth:`look` renders the camera (:class:`worlds.render.OffscreenCamera`, a
    ``resolution``-pixel square), pixelizes the frame to ``n_pixels`` x ``n_pixels``
    superpixels (:func:`worlds.encoders.pixelize`) and returns them followed by their
    complements (:func:`worlds.encoders.with_complements`): ``2 * n_pixels**2`` values
    in [0, 1]. :attr:`frame` (uint8 RGB) and :attr:`pixels` keep the last look, for a
    world's ``render()`` and ``pixel_view()``. Close it with the world.
    """

    def __init__(self, model, data, camera: str | int, resolution: int, n_pixels: int) -> None:
        from worlds.render import OffscreenCamera

        self.camera = OffscreenCamera(model, data, camera, resolution, resolution)
        self.camera_id = self.camera.camera_id
        self.n_pixels = int(n_pixels)
        self.frame = np.zeros((resolution, resolution, 3), np.uint8)
        self.pixels = np.zeros((self.n_pixels, self.n_pixels))

    def look(self) -> np.ndarray:
        """Render, pixelize and return the view with its complements, shape (2 * n_pixels**2,)."""
        self.frame = self.camera.frame()
        self.pixels = pixelize(self.frame, self.n_pixels)
        return with_complements(self.pixels)

    def names(self) -> list[str]:
        """The names of :meth:`look`'s elements: ``pixel[r,c]`` row by row, then ``complement[r,c]``."""
        cells = [f"{r},{c}" for r in range(self.n_pixels) for c in range(self.n_pixels)]
        return [f"pixel[{cell}]" for cell in cells] + [f"complement[{cell}]" for cell in cells]

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's position (3,), metres, and rotation (w, x, y, z) in the world frame now (see ``World.camera_pose``)."""
        import mujoco

        data = self.camera.data
        rotation = np.empty(4)
        mujoco.mju_mat2Quat(rotation, np.asarray(data.cam_xmat[self.camera_id], dtype=np.float64))
        return np.array(data.cam_xpos[self.camera_id], dtype=np.float64), rotation

    @property
    def closed(self) -> bool:
        return self.camera.closed

    def close(self) -> None:
        self.camera.close()


# From a scene to MuJoCo ----------------------------------------------------------------------------


def to_xml(root, precision: int = 17) -> str:
    """The scene as MJCF text, without PyMJCF's bookkeeping: no generated names, no default class ``/``.

    ``precision``: significant digits of each float (17 keeps every bit).

    Texture files are referred to by PyMJCF's asset names (the file's stem, a hash and
    its extension); :func:`compile_model` and :func:`to_spec` pass the files' contents
    along, :func:`export` writes them beside the XML.
    """
    from lxml import etree

    tree = etree.fromstring(root.to_xml_string(precision=precision, pretty_print=False))
    for element in tree.iter():
        if str(element.get("name", "")).startswith("//unnamed_"):
            del element.attrib["name"]
        if element.get("class") == "/":
            del element.attrib["class"]
    for default in tree.findall("default"):
        for inner in [
            child for child in default if child.tag == "default" and child.get("class") is None
        ]:
            index = list(default).index(inner)
            default.remove(inner)
            for offset, child in enumerate(inner):
                default.insert(index + offset, child)
        if len(default) == 0 and not default.attrib:
            tree.remove(default)
    etree.indent(tree, space="  ")
    return etree.tostring(tree, encoding="unicode") + "\n"


def compile_model(source):
    """Compile a scene (a PyMJCF root) or an MJCF file (a path) to a ``mujoco.MjModel``.

    Raises ``ValueError`` naming the scene or file, with MuJoCo's message, when it does
    not exist or does not compile.
    """
    import mujoco

    if isinstance(source, (str, Path)):
        what = f"MJCF file {str(source)!r}"
        if not Path(source).is_file():
            raise ValueError(f"{what}: no such file")
        load = lambda: mujoco.MjModel.from_xml_path(str(source))  # noqa: E731
    else:
        what = f"scene {source.model!r}"
        load = lambda: mujoco.MjModel.from_xml_string(to_xml(source), source.get_assets())  # noqa: E731
    try:
        return load()
    except ValueError as error:
        raise ValueError(f"{what} does not compile: {str(error).strip()}") from None


def to_spec(root):
    """The scene as a ``mujoco.MjSpec``, for a world that edits it (sizes, files, deletions) before compiling."""
    import mujoco

    return mujoco.MjSpec.from_string(to_xml(root), assets=root.get_assets())


def export(root, directory: str | Path, file_name: str | None = None) -> Path:
    """Write the scene to ``directory/file_name`` (default ``<model>.xml``) with its texture files beside it; return the XML's path."""
    directory = Path(directory)
    file_name = file_name or f"{root.model}.xml"
    if not file_name.endswith(".xml"):
        raise ValueError(f"parts.export: the file name must end with .xml, got {file_name!r}")
    directory.mkdir(parents=True, exist_ok=True)
    for asset, contents in root.get_assets().items():
        (directory / asset).write_bytes(
            contents if isinstance(contents, bytes) else contents.encode()
        )
    path = directory / file_name
    path.write_text(to_xml(root, precision=EXPORT_PRECISION))
    return path
