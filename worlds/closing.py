"""One behaviour after ``close()`` for every world: a call that needs the world raises the same
one-line ``ValueError``, ``world 'NAME': step after close(); make a new world``.

:class:`Closable` is a mixin placed before :class:`becca.World` in a world's bases. It guards
the methods in :data:`GUARDED` wherever a subclass or another base defines them
(``__init_subclass__`` wraps each; those a world leaves to :class:`becca.World`, such as
``render`` returning None, stay as they are), and marks the world closed when any ``close()`` of it returns; ``close()`` stays
safe to call twice. The world checker (:func:`worlds.check`) asks it of every world it makes.
"""

from __future__ import annotations

import functools
from typing import Any

GUARDED = (
    "reset",
    "step",
    "render",
    "pixel_view",
    "camera_pose",
    "expert_action",
    "snapshot",
    "restore",
)
"""The methods that raise after ``close()``."""


def closed_error(name: str, call: str) -> ValueError:
    """The error of ``call`` (a method's name) on the closed world ``name``."""
    return ValueError(f"world {name!r}: {call} after close(); make a new world")


def _guard(method, call: str):
    @functools.wraps(method)
    def guarded(self, *args: Any, **kwargs: Any):
        if self.__dict__.get("_closed_world", False):
            raise closed_error(self.name, call)
        return method(self, *args, **kwargs)

    guarded._closing_guard = True
    return guarded


def _closing(method):
    @functools.wraps(method)
    def close(self) -> None:
        try:
            method(self)
        finally:
            self.__dict__["_closed_world"] = True

    close._closing_guard = True
    return close


class Closable:
    """Mixin: after ``close()``, the methods of :data:`GUARDED` raise :func:`closed_error`."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        from becca.world import World

        for call in GUARDED:  # defined here or by another base (Snapshots), not World's default
            method = getattr(cls, call, None)
            if method is getattr(World, call, None) or not callable(method):
                continue
            if not getattr(method, "_closing_guard", False):
                setattr(cls, call, _guard(method, call))
        close = cls.__dict__.get("close")
        if callable(close) and not getattr(close, "_closing_guard", False):
            cls.close = _closing(close)

    def close(self) -> None:
        """Release what the world holds; the methods of :data:`GUARDED` raise from then on."""
        try:
            super().close()  # type: ignore[misc]
        finally:
            self.__dict__["_closed_world"] = True
