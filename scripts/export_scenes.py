"""Write the MJCF scene of each MuJoCo world to ``assets/scenes/<world>.xml``.

The worlds compose their scenes in code from :mod:`worlds.parts` (``worlds.<world>.scene()``);
these files are the same scenes as plain MJCF, for reading beside the code, opening in
MuJoCo's ``simulate`` viewer, or passing to a world as ``model=`` (mural). Texture files
are referred to where they lie, in ``assets/textures/``. ``tests/test_scenes.py`` checks
that the files match the code, so rerun this after changing a scene::

    python scripts/export_scenes.py
"""

from __future__ import annotations

import sys
from pathlib import Path

from worlds import arm_camera, mural, parts, reach, tracking

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "assets" / "scenes"
TEXTURES = REPO / "assets" / "textures"
WORLDS = {"mural": mural, "reach": reach, "arm_camera": arm_camera, "tracking": tracking}


def scene_xml(world: str) -> str:
    """The MJCF text of ``worlds.<world>.scene()``, its texture files referred to in ``assets/textures/``."""
    root = WORLDS[world].scene()
    text = parts.to_xml(root, precision=parts.EXPORT_PRECISION)
    for asset, contents in root.get_assets().items():
        stem, _, suffix = asset.rpartition(".")
        original = TEXTURES / f"{stem.rsplit('-', 1)[0]}.{suffix}"
        if not original.is_file() or original.read_bytes() != contents:
            raise SystemExit(
                f"export_scenes: texture {asset!r} of the {world} scene is not a file of {TEXTURES}"
            )
        text = text.replace(f'"{asset}"', f'"../textures/{original.name}"')
    return text


def main() -> int:
    SCENES.mkdir(parents=True, exist_ok=True)
    for world in WORLDS:
        path = SCENES / f"{world}.xml"
        path.write_text(scene_xml(world))
        print(f"wrote {path.relative_to(REPO)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
