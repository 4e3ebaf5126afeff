"""The MuJoCo worlds' scenes as plain MJCF files, ``assets/scenes/<world>.xml``.

The worlds compose their scenes in code from :mod:`worlds.parts` (``worlds.<world>.scene()``);
these files are the same scenes as plain MJCF, for reading beside the code, opening in
MuJoCo's ``simulate`` viewer, or passing to a world as ``model=`` (mural). Texture files
are referred to where they lie, in ``assets/textures/``. :func:`scene_xml` gives a
scene's text; ``scripts/export_scenes.py`` writes the files, and ``tests/test_scenes.py``
keeps them equal to the code.
"""

from __future__ import annotations

from pathlib import Path

from worlds import arm_camera, mural, parts, reach, tracking
from worlds.data import ASSETS, SCENES, TEXTURES

__all__ = ["ASSETS", "SCENES", "TEXTURES", "WORLDS", "scene_xml", "export"]
WORLDS = {"mural": mural, "reach": reach, "arm_camera": arm_camera, "tracking": tracking}
"""The world modules whose ``scene()`` has a file in :data:`SCENES`."""


def scene_xml(world: str) -> str:
    """The MJCF text of ``worlds.<world>.scene()``, its texture files referred to in ``assets/textures/``."""
    root = WORLDS[world].scene()
    text = parts.to_xml(root, precision=parts.EXPORT_PRECISION)
    for asset, contents in root.get_assets().items():
        stem, _, suffix = asset.rpartition(".")
        original = TEXTURES / f"{stem.rsplit('-', 1)[0]}.{suffix}"
        if not original.is_file() or original.read_bytes() != contents:
            raise ValueError(f"texture {asset!r} of the {world} scene is not a file of {TEXTURES}")
        text = text.replace(f'"{asset}"', f'"../textures/{original.name}"')
    return text


def export() -> list[Path]:
    """Write every scene of :data:`WORLDS` to ``assets/scenes/<world>.xml``; the paths written."""
    SCENES.mkdir(parents=True, exist_ok=True)
    written = []
    for world in WORLDS:
        path = SCENES / f"{world}.xml"
        path.write_text(scene_xml(world))
        written.append(path)
    return written
