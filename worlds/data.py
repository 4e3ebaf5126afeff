"""Where the package's data files are: the wall textures and the MJCF scenes.

The repository keeps them in one place, its top-level ``assets/``
(``textures/*.png``, drawn by scripts/make_textures.py; ``scenes/*.xml``, written by
scripts/export_scenes.py). A wheel or sdist built from it carries a copy inside this
package, ``worlds/assets/`` (setup.py's build step), which an installed package reads;
a checkout or an editable install reads the repository's ``assets/`` itself.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ASSETS", "TEXTURES", "SCENES"]

_PACKAGE = Path(__file__).resolve().parent


def _assets() -> Path:
    packaged = _PACKAGE / "assets"
    return packaged if packaged.is_dir() else _PACKAGE.parent / "assets"


#: The assets directory in use: the installed package's copy, else the repository's.
ASSETS = _assets()
#: Wall textures, ``<name>.png`` (``bar``, ``bars``, ``cross``, ``natural``).
TEXTURES = ASSETS / "textures"
#: The built-in worlds' scenes as plain MJCF, ``<world>.xml``.
SCENES = ASSETS / "scenes"
