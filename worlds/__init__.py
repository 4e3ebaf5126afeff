"""The worlds BECCA is measured in, behind one registry.

``worlds.make(name, **options)`` builds a world; ``worlds.available()`` lists the
names with a short description. A world module registers its factories with
:func:`register`; names with a prefix and a colon (``dmc:reacher-easy``,
``gym:CartPole-v1``) are handled by prefix factories registered with
:func:`register_prefix`. When Gymnasium is installed, ``import worlds`` also registers
every world with it as ``becca/<name>-v0`` (:mod:`worlds.gym_adapter`), so
``gymnasium.make("becca/mural-v0")`` works. ``worlds.check(world)`` (:func:`worlds.world_checker.check_world`) reports what
a world does wrong.

Worlds from outside this package are found, on first use of the registry, in:

- installed distributions' entry points in the group ``becca.worlds``
  (:data:`ENTRY_POINT_GROUP`): each names a module, imported, whose :func:`register`
  decorators run, or a function, called with no arguments;
- the modules named in the environment variable ``BECCA_WORLD_MODULES``
  (comma-separated, importable from ``sys.path``);
- the files ``*.py`` in the directories of ``BECCA_WORLDS_DIR`` (separated by
  ``os.pathsep``; default ``./becca_worlds`` when it exists), except those starting
  with ``_`` or ``test_``; each is imported as ``becca_worlds.<file stem>``
  (:func:`load_file`). ``becca new-world`` writes there.

A source that fails to load (an import error, ``sys.exit`` or ``KeyboardInterrupt``
raised by its import, a name or prefix already taken) is skipped:
the failure is logged as a warning, listed by :func:`load_problems` and by
``becca worlds``, and named when :func:`make` cannot find a world.
"""

from __future__ import annotations

import importlib.util

from worlds import registry
from worlds.registry import *  # noqa: F403  (the registry's public names: make, register, ...)
from worlds.render import guard_imports
from worlds.world_checker import check_world as check

__all__ = [*registry.__all__, "check", "registry"]

# Libraries whose own LLVM crashes the process when loaded after Mesa's (triton, which torch
# imports) are refused with one line instead, and imported before a world's first render
# (worlds/render.py says why).
guard_imports()

# After `import worlds`, gymnasium.make("becca/<name>-v0") works for the built-in worlds; plugin
# and file worlds are registered too once the registry has loaded them (first use, or refresh()).
if importlib.util.find_spec("gymnasium") is not None:
    from worlds.gym_adapter import register_envs

    registry.after_load(register_envs)
    register_envs()
