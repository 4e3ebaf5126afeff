"""Fixtures shared by the test modules."""

from __future__ import annotations

import signal
import sys

import pytest

import worlds


def pytest_sessionstart(session):
    """Give SIGINT back its default where the suite was started with it ignored (a shell's
    background job): every child would inherit the ignoring, and the fault tests send SIGINT.
    A Python handler, unlike an ignored signal, is reset to the default in a child on exec."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def registry(monkeypatch):
    """A copy of the world registry and its load problems for the test, without the caller's
    world variables (``BECCA_WORLDS_DIR``, ``BECCA_WORLD_MODULES``): worlds the test registers,
    the problems it meets and the modules it imports for them are gone afterwards."""
    worlds.available()
    monkeypatch.setattr(worlds.registry, "_REGISTRY", dict(worlds.registry._REGISTRY))
    monkeypatch.setattr(worlds.registry, "_PROBLEMS", list(worlds.registry._PROBLEMS))
    monkeypatch.delenv(worlds.WORLDS_DIR_VARIABLE, raising=False)
    monkeypatch.delenv(worlds.WORLD_MODULES_VARIABLE, raising=False)
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.endswith("_worlds") or name.startswith(worlds.registry.FILE_PACKAGE + "."):
            del sys.modules[name]
