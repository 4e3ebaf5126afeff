"""Materials of a scene's geoms: plain, checkered or textured from a PNG."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .scene import given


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
        "material", name=name, **given(texture=texture, texrepeat=texrepeat, rgba=rgba), **finish
    )
