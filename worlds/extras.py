"""Which extra of the ``becca-testbed`` distribution installs which optional module.

:func:`missing_dependency` turns the ImportError of a module that is not installed into one
line naming what to install (``pip install 'becca-testbed[worlds]'``); the command line
prints it in place of a traceback, and :class:`~worlds.gym_adapter.GymWorld` raises it when a
Gymnasium env cannot load its own dependencies.
"""

from __future__ import annotations

__all__ = ["EXTRAS", "install_hint", "missing_dependency"]

#: Top-level import names, by what installs them: an extra of becca-testbed, or a package spec.
EXTRAS: dict[str, str] = {
    **dict.fromkeys(
        ("mujoco", "dm_control", "dm_env", "cv2", "gymnasium", "imageio", "lxml"),
        "becca-testbed[worlds]",
    ),
    **dict.fromkeys(
        (
            "mcap",
            "mcap_protobuf",
            "foxglove_schemas_protobuf",
            "google",
            "matplotlib",
            "imageio_ffmpeg",
            "tqdm",
            "threadpoolctl",
        ),
        "becca-testbed[testbed]",
    ),
    **dict.fromkeys(("minari", "h5py"), "becca-testbed[minari]"),
    "ray": "becca-testbed[ray]",
    **dict.fromkeys(("stable_baselines3", "torch"), "becca-testbed[ppo]"),
    "pytest": "becca-testbed[dev]",
    "argcomplete": "becca-testbed[testbed]",
    # Gymnasium's own extras, for its envs that need them (gym:LunarLander-v3, gym:ALE/...).
    "Box2D": "gymnasium[box2d]",
    "ale_py": "gymnasium[atari]",
}


def install_hint(module: str) -> str | None:
    """What installs the top-level module ``module``, as a pip argument, or None when unknown."""
    return EXTRAS.get(module.split(".")[0])


def missing_dependency(error: BaseException, what: str | None = None) -> str | None:
    """One line for an ImportError of a module that is not installed, or None for any other error.

    ``what`` names what needed it (``"gym:HalfCheetah-v5"``); the line names the module and,
    where :data:`EXTRAS` knows it, the ``pip install`` that brings it.
    """
    if not isinstance(error, ModuleNotFoundError) or not error.name:
        return None
    module = error.name.split(".")[0]
    hint = install_hint(module)
    line = (
        f"{what} needs the Python module {module!r}, which is not installed"
        if what
        else f"the Python module {module!r} is not installed"
    )
    return f"{line}; install it with: pip install '{hint}'" if hint else line
