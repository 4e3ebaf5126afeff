"""The world registry: names to factories, and the world sources found on first use.

The package :mod:`worlds` re-exports its public names (``worlds.make``,
``worlds.register``, ...); see the package's docstring for where worlds come from.
World modules register with :func:`register` and :func:`register_prefix`.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import inspect
import logging
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from becca.world import World

__all__ = [
    "World",
    "make",
    "available",
    "register",
    "register_prefix",
    "entries",
    "load_file",
    "load_problems",
    "refresh",
    "after_load",
    "ENTRY_POINT_GROUP",
    "WORLDS_DIR_VARIABLE",
    "WORLD_MODULES_VARIABLE",
    "DEFAULT_WORLDS_DIR",
]

ENTRY_POINT_GROUP = "becca.worlds"
WORLDS_DIR_VARIABLE = "BECCA_WORLDS_DIR"
WORLD_MODULES_VARIABLE = "BECCA_WORLD_MODULES"
# Searched (relative to the current directory) when BECCA_WORLDS_DIR is unset.
DEFAULT_WORLDS_DIR = "becca_worlds"
# Package name under which world files are imported.
FILE_PACKAGE = "becca_worlds"

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Entry:
    name: str
    factory: Callable[..., World]
    description: str
    source: str = "worlds"


@dataclass(frozen=True)
class LoadProblem:
    """A source of worlds that was skipped: where it is and what went wrong."""

    source: str
    error: str

    def __str__(self) -> str:
        return f"skipped {self.source}: {self.error}"


_REGISTRY: dict[str, Entry] = {}
_PREFIXES: dict[str, Entry] = {}
_PROBLEMS: list[LoadProblem] = []
# Modules that register worlds when imported; loaded on first use of the registry.
_MODULES = [
    "worlds.classic",
    "worlds.reach",
    "worlds.arm_camera",
    "worlds.mural",
    "worlds.tracking",
    "worlds.dmc",
    "worlds.gym_adapter",
    "worlds.bsuite_adapter",
    "worlds.distracted",
    "worlds.families",
]
_loaded = False
_AFTER_LOAD: list[Callable[[], Any]] = []
# Where the worlds being registered now come from, while a plugin or file loads.
_loading: str | None = None


def register(name: str, description: str, *, source: str | None = None) -> Callable:
    """Decorator: register ``factory(**options) -> World`` under ``name``.

    ``source`` says where the world comes from (default: the plugin or file being
    loaded, else ``"worlds"``, shown as the factory's module). Raises ``ValueError``
    when another module already registered ``name``.
    """
    source = source or _loading or "worlds"

    def decorate(factory: Callable[..., World]) -> Callable[..., World]:
        taken = _REGISTRY.get(name)
        if taken is not None and _origin(taken.factory) != _origin(factory):
            raise ValueError(
                f"world {name!r} is already registered by {_origin(taken.factory)}; register this one under another name"
            )
        _REGISTRY[name] = Entry(name, factory, description, source)
        return factory

    return decorate


def _origin(factory: Callable) -> str:
    return f"{getattr(factory, '__module__', '?')}.{getattr(factory, '__qualname__', '?')}"


def register_prefix(prefix: str, description: str) -> Callable:
    """Decorator: register ``factory(rest, **options) -> World`` for names ``prefix:rest``.

    Raises ``ValueError`` when another module registered ``prefix`` (``gym``, ``dmc``):
    a plugin cannot take over a prefix.
    """

    source = _loading or "worlds"

    def decorate(factory: Callable[..., World]) -> Callable[..., World]:
        taken = _PREFIXES.get(prefix)
        if taken is not None and _origin(taken.factory) != _origin(factory):
            by = "" if source == "worlds" else f" ({source})"
            raise ValueError(
                f"world prefix {prefix + ':'!r} is already registered by {_origin(taken.factory)}; "
                f"{_origin(factory)}{by} may not replace it: register another prefix"
            )
        _PREFIXES[prefix] = Entry(prefix + ":", factory, description, source)
        return factory

    return decorate


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in _MODULES:
        importlib.import_module(module)
    _load_external()
    _after_load()


def refresh() -> list[LoadProblem]:
    """Look again for plugins, world modules and world files (e.g. after installing a plugin in a running session).

    Sources already imported stay as they are; the problems are those of this search. Returns :func:`load_problems`.
    """
    if not _loaded:
        _load()
    else:
        _PROBLEMS.clear()
        importlib.invalidate_caches()
        _load_external()
        _after_load()
    return list(_PROBLEMS)


def after_load(hook: Callable[[], Any]) -> None:
    """Call ``hook()`` each time the registry has loaded world sources (on first use, and on :func:`refresh`).

    The package uses it to register the worlds with Gymnasium (:func:`worlds.gym_adapter.register_envs`).
    """
    _AFTER_LOAD.append(hook)


def _after_load() -> None:
    for hook in _AFTER_LOAD:
        hook()


def _load_external() -> None:
    """Import the worlds of plugins (entry points), of BECCA_WORLD_MODULES and of the world directories, skipping failures."""
    for entry_point in metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = getattr(entry_point, "dist", None)
        where = f"plugin {entry_point.name!r} ({entry_point.value}" + (
            f", from {dist.name} {dist.version})" if dist else ")"
        )
        with _skipping(where):
            loaded = entry_point.load()
            if callable(loaded) and not inspect.isclass(loaded):
                loaded()
    for module in filter(
        None, (m.strip() for m in os.environ.get(WORLD_MODULES_VARIABLE, "").split(","))
    ):
        with _skipping(f"module {module!r} (from {WORLD_MODULES_VARIABLE})"):
            importlib.import_module(module)
    for directory in _world_dirs():
        for path in sorted(directory.glob("*.py")):
            if not path.name.startswith(("_", "test_")):
                with _skipping(_file_source(path)):
                    load_file(path)


def _world_dirs() -> list[Path]:
    """The directories of BECCA_WORLDS_DIR, or ./becca_worlds when that is unset and exists; a named directory that is missing is a problem."""
    value = os.environ.get(WORLDS_DIR_VARIABLE)
    if value is None:
        default = Path(DEFAULT_WORLDS_DIR)
        return [default] if default.is_dir() else []
    dirs = []
    for part in filter(None, value.split(os.pathsep)):
        path = Path(part).expanduser()
        if path.is_dir():
            dirs.append(path)
        else:
            _problem(f"directory {part!r} (from {WORLDS_DIR_VARIABLE})", "no such directory")
    return dirs


def _problem(source: str, error: str) -> None:
    problem = LoadProblem(source, error)
    if problem not in _PROBLEMS:
        _PROBLEMS.append(problem)
        _log.warning("becca worlds: %s", problem)


@contextlib.contextmanager
def _attributed(source: str) -> Iterator[None]:
    """Worlds registered inside come from ``source``; when it fails, they are unregistered again."""
    global _loading
    outer, _loading = _loading, source
    try:
        yield
    except BaseException:
        for table in (_REGISTRY, _PREFIXES):
            for name in [name for name, entry in table.items() if entry.source == source]:
                del table[name]
        raise
    finally:
        _loading = outer


@contextlib.contextmanager
def _skipping(source: str) -> Iterator[None]:
    """Load worlds from ``source``; a failure is recorded as a problem, not raised."""
    try:
        with _attributed(source):
            yield
    except (Exception, SystemExit, KeyboardInterrupt) as error:
        # A broken plugin must not take the registry down, nor end the program from its import.
        _problem(source, f"{type(error).__name__}: {error}")


def _file_source(path: Path) -> str:
    return f"file {str(path.resolve())!r}"


def load_file(path: str | os.PathLike):
    """Import the world module at ``path`` (a ``.py`` file) as ``becca_worlds.<stem>`` and return it.

    Its :func:`register` calls record the file as the worlds' source. Loading the same
    file again returns the module already loaded. Raises ``ValueError`` when the file
    does not exist or another file of the same stem was loaded, and whatever the
    module raises when it fails to import (then nothing it registered stays).
    """
    path = Path(path).resolve()
    name = f"{FILE_PACKAGE}.{path.stem}"
    loaded = sys.modules.get(name)
    if loaded is not None:
        if Path(getattr(loaded, "__file__", "")).resolve() == path:
            return loaded
        raise ValueError(
            f"world file {str(path)!r}: a world module named {path.stem!r} was already loaded from {loaded.__file__!r}; rename one of them"
        )
    if not (path.is_file() and path.suffix == ".py"):
        raise ValueError(f"world file {str(path)!r}: no such Python file")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        with _attributed(_file_source(path)):
            spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load_problems() -> list[LoadProblem]:
    """The world sources skipped so far (plugins, modules, files that failed to load), in the order met."""
    _load()
    return list(_PROBLEMS)


def available() -> dict[str, str]:
    """Registered world names mapped to a one-line description (prefixes end with ``:``)."""
    _load()
    names = {name: entry.description for name, entry in sorted(_REGISTRY.items())}
    names.update({entry.name + "<name>": entry.description for entry in _PREFIXES.values()})
    return names


def entries() -> list[Entry]:
    """The registry's entries, with where each comes from."""
    _load()
    return list(_REGISTRY.values()) + list(_PREFIXES.values())


def make(name: str, **options: Any) -> World:
    """Build the world registered as ``name`` with ``options``.

    Raises ``ValueError`` listing what exists for an unknown name, and listing the
    accepted options for an unknown option.
    """
    _load()
    if ":" in name:
        prefix, rest = name.split(":", 1)
        if prefix not in _PREFIXES:
            raise ValueError(
                f"unknown world prefix {prefix + ':'!r}; known prefixes: {', '.join(p + ':' for p in sorted(_PREFIXES))}"
            )
        return _call(_PREFIXES[prefix].factory, name, options, rest)
    if name not in _REGISTRY:
        skipped = "".join(f"; {problem}" for problem in _PROBLEMS)
        raise ValueError(
            f"unknown world {name!r}; available worlds: {', '.join(available())}{skipped}"
        )
    return _call(_REGISTRY[name].factory, name, options)


def _call(factory: Callable[..., World], name: str, options: dict[str, Any], *args: Any) -> World:
    from worlds.options import canonical_options

    parameters = inspect.signature(factory).parameters
    options, given = canonical_options(name, options, parameters)
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())
    accepted = [
        p
        for p, v in parameters.items()
        if v.kind is inspect.Parameter.KEYWORD_ONLY
        or (v.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD and p not in ("name", "task"))
    ]
    unknown = [key for key in options if key not in parameters]
    if unknown and not takes_any:
        raise ValueError(
            f"world {name!r} has no option {unknown[0]!r}; its options are: {', '.join(accepted) or '(none)'}"
        )
    try:
        return factory(*args, **options)
    except ValueError as error:
        renamed = [(new, old) for new, old in given.items() if repr(new) in str(error)]
        if not renamed:
            raise
        new, old = renamed[0]
        # Name the option as it was given, and what it is called now.
        raise ValueError(str(error).replace(repr(new), f"{old!r} (now {new!r})", 1)) from None
