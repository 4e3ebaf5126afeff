"""The named wall textures of the mural worlds (``assets/textures/*.png``, drawn by
``scripts/make_textures.py``) and the check that a texture given by name or path is a
readable image."""

from __future__ import annotations

from pathlib import Path

from worlds.data import TEXTURES

# The named textures: the installed package's copy, or the repository's assets/textures.
TEXTURE_DIR = TEXTURES


def textures() -> dict[str, Path]:
    """The named wall textures (``assets/textures/*.png``, drawn by scripts/make_textures.py)."""
    return {path.stem: path for path in sorted(TEXTURE_DIR.glob("*.png"))}


def resolve_texture(texture: str | Path) -> Path:
    """The PNG file for a texture name or path; ``ValueError`` naming the file when it is missing or not a readable image."""
    import cv2

    named = textures()
    path = named.get(str(texture), Path(texture))
    if not path.is_file():
        raise ValueError(
            f"texture {str(texture)!r}: no such file {str(path)!r}; give a path to a PNG or one of the named textures: {', '.join(named)}"
        )
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None or image.ndim not in (2, 3) or min(image.shape[:2]) < 2:
        raise ValueError(
            f"texture {str(path)!r}: not a readable image (expected a PNG of at least 2x2 pixels)"
        )
    return path.resolve()
