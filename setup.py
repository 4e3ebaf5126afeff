"""Build step: the repository's top-level ``assets/`` goes into the built package as ``worlds/assets/``.

``assets/`` (wall textures, MJCF scenes) is the one place these files live in the
repository; wheels and sdists built from it carry a copy inside the ``worlds`` package,
so that an installed ``becca`` finds them (:mod:`worlds.data`). Everything else about
the build is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ASSETS = Path(__file__).resolve().parent / "assets"


class BuildWithAssets(build_py):
    """``build_py`` that also copies ``assets/`` to ``<build>/worlds/assets/`` (not for editable installs, which read ``assets/`` in place)."""

    def run(self) -> None:
        super().run()
        if not getattr(self, "editable_mode", False):
            shutil.copytree(ASSETS, Path(self.build_lib) / "worlds" / "assets", dirs_exist_ok=True)


setup(cmdclass={"build_py": BuildWithAssets})
