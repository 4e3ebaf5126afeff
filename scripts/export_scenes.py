"""Write the MJCF scene of each MuJoCo world to ``assets/scenes/<world>.xml`` (:mod:`worlds.scenes`).

``tests/test_scenes.py`` checks that the files match the code, so rerun this after
changing a scene::

    python scripts/export_scenes.py
"""

from __future__ import annotations

import sys

from worlds import scenes


def main() -> int:
    try:
        written = scenes.export()
    except ValueError as error:
        raise SystemExit(f"export_scenes: {error}") from None
    for path in written:
        print(f"wrote {path.relative_to(scenes.ASSETS.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
