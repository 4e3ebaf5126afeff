"""The worlds BECCA is measured in, behind one registry.

``worlds.make(name, **options)`` builds a world; ``worlds.available()`` lists the
names with a short description. A world module registers its factories with
:func:`register`; names with a prefix and a colon (``dmc:reacher-easy``,
``gym:CartPole-v1``) are handled by prefix factories registered with
:func:`register_prefix`.
"""
from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass
from typing import Any, Callable

from becca.world import World

__all__ = ["World", "make", "available", "register", "register_prefix"]


@dataclass(frozen=True)
class Entry:
    name: str
    factory: Callable[..., World]
    description: str
    source: str = "worlds"


_REGISTRY: dict[str, Entry] = {}
_PREFIXES: dict[str, Entry] = {}
# Modules that register worlds when imported; loaded on first use of the registry.
_MODULES = ["worlds.classic", "worlds.reach", "worlds.arm_camera", "worlds.mural", "worlds.dmc", "worlds.gym_adapter"]
_loaded = False


def register(name: str, description: str, *, source: str = "worlds") -> Callable:
    """Decorator: register ``factory(**options) -> World`` under ``name``."""

    def decorate(factory: Callable[..., World]) -> Callable[..., World]:
        _REGISTRY[name] = Entry(name, factory, description, source)
        return factory

    return decorate


def register_prefix(prefix: str, description: str) -> Callable:
    """Decorator: register ``factory(rest, **options) -> World`` for names ``prefix:rest``."""

    def decorate(factory: Callable[..., World]) -> Callable[..., World]:
        _PREFIXES[prefix] = Entry(prefix + ":", factory, description)
        return factory

    return decorate


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in _MODULES:
        importlib.import_module(module)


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
            raise ValueError(f"unknown world prefix {prefix + ':'!r}; known prefixes: {', '.join(p + ':' for p in sorted(_PREFIXES))}")
        return _call(_PREFIXES[prefix].factory, name, options, rest)
    if name not in _REGISTRY:
        raise ValueError(f"unknown world {name!r}; available worlds: {', '.join(available())}")
    return _call(_REGISTRY[name].factory, name, options)


def _call(factory: Callable[..., World], name: str, options: dict[str, Any], *args: Any) -> World:
    parameters = inspect.signature(factory).parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())
    accepted = [p for p, v in parameters.items() if v.kind is inspect.Parameter.KEYWORD_ONLY or (v.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD and p not in ("name", "task"))]
    unknown = [key for key in options if key not in parameters]
    if unknown and not takes_any:
        raise ValueError(f"world {name!r} has no option {unknown[0]!r}; its options are: {', '.join(accepted) or '(none)'}")
    return factory(*args, **options)
