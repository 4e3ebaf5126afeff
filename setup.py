"""Build step: the repository's top-level ``assets/`` goes into the built package as ``worlds/assets/``,
and the world authoring guide ``docs/authoring-worlds.md`` as ``testbed/guides/``.

``assets/`` (wall textures, MJCF scenes) and ``docs/`` are the one place these files live
in the repository; wheels and sdists built from it carry a copy inside the packages, so
that an installed ``becca`` finds them (:mod:`worlds.data`; ``becca new-world --guide``,
:func:`testbed.scaffold.guide_path`). Everything else about the build is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
ASSETS = ROOT / "assets"
GUIDES = [ROOT / "docs" / "authoring-worlds.md"]


class BuildWithAssets(build_py):
    """``build_py`` that also copies ``assets/`` to ``<build>/worlds/assets/`` and the guides to
    ``<build>/testbed/guides/`` (not for editable installs, which read them in place)."""

    def run(self) -> None:
        super().run()
        if not getattr(self, "editable_mode", False):
            build = Path(self.build_lib)
            shutil.copytree(ASSETS, build / "worlds" / "assets", dirs_exist_ok=True)
            (build / "testbed" / "guides").mkdir(parents=True, exist_ok=True)
            for guide in GUIDES:
                shutil.copy2(guide, build / "testbed" / "guides" / guide.name)


setup(cmdclass={"build_py": BuildWithAssets})
