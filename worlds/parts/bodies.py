"""The fixed and moved bodies of a scene: the floor, a textured wall, a target the world moves."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .materials import material
from .scene import VISUAL_ONLY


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
