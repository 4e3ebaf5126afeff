"""The scene itself: an empty scene with the fast offscreen-rendering settings, a light, and the
way from a scene to MuJoCo (a compiled ``MjModel``, an ``MjSpec``, clean MJCF text or a file)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

# Digits of the floats in an exported MJCF file: short enough that computed values such
# as 2e-3 * 200**2 read "80". Compiling uses 17 digits, every bit of the value.
EXPORT_PRECISION = 12
# What a geom of a part never does: collide (the worlds' scenes are kinematic or servoed).
VISUAL_ONLY = {"contype": 0, "conaffinity": 0}


def mjcf():
    """``dm_control.mjcf``, imported after the offscreen GL backend is chosen (dm_control picks one on import,
    and left to itself tries GLFW, which warns on a machine without a display)."""
    from worlds.render import ensure_backend

    try:
        ensure_backend()
    except RuntimeError:
        pass  # building a scene needs no OpenGL; a world that renders reports the missing backend itself
    from dm_control import mjcf

    return mjcf


def given(**attributes: Any) -> dict[str, Any]:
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
    root = mjcf().RootElement(model=model)
    root.compiler.angle = "radian"
    root.option.timestep = timestep
    root.option.integrator = "implicitfast"
    if not (gravity and contact):
        root.option.flag.set_attributes(
            **given(gravity=None if gravity else "disable", contact=None if contact else "disable")
        )
    if extent is not None or center is not None:
        root.statistic.set_attributes(**given(extent=extent, center=center))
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
    root.visual.map.set_attributes(**given(znear=znear, zfar=zfar))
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
        for key, value in given(diffuse=diffuse, ambient=ambient, specular=specular).items()
    }
    return root.worldbody.add(
        "light", name=name, directional=True, pos=pos, dir=direction, castshadow=False, **colours
    )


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
