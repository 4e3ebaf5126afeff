"""World plugins: entry points of installed distributions, BECCA_WORLD_MODULES, world directories; broken ones are skipped."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import worlds

DEMO = '''
import numpy as np

import worlds
from becca.checks import check_vector
from becca.world import World


class Coin(World):
    """Guess the side a coin shows: 2 sensors, 2 actions, +1 for a right guess."""

    n_observations = 2
    n_actions = 2

    def __init__(self, *, name="{name}"):
        super().__init__()
        self.name = name

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.side = int(self.rng.integers(2))
        return np.eye(2)[self.side]

    def step(self, action):
        action = check_vector(action, 2, what="action for world {name!r}")
        reward = 1.0 if action[self.side] > 0.5 and action[1 - self.side] <= 0.5 else 0.0
        return self.reset(int(self.rng.integers(1 << 30))), reward

    def expert_action(self):
        return np.eye(2)[self.side]


@worlds.register("{name}", "guess the coin (a plugin's world)")
def coin():
    return Coin()


def register_more():
    worlds.register("{name}_too", "the coin again, registered by a function")(lambda: Coin(name="{name}_too"))
'''


def distribution(site: Path, dist: str, version: str, entry_points: dict[str, str]) -> None:
    """An installed distribution as importlib.metadata sees one: a .dist-info with METADATA and entry_points.txt."""
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    lines = "".join(f"{name} = {value}\n" for name, value in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{worlds.ENTRY_POINT_GROUP}]\n{lines}")


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A sys.path directory holding a good plugin, one whose module is missing, one that raises and one that takes a built-in name."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "coin_worlds.py").write_text(DEMO.format(name="coin"))
    (site / "raising_worlds.py").write_text(
        "raise ImportError(\"needs the package 'nothing', which is not installed\")\n"
    )
    (site / "greedy_worlds.py").write_text(
        "import worlds\nworlds.register('coin_spare', 'registered before the clash')(lambda: None)\nworlds.register('mural', 'a second mural')(lambda: None)\n"
    )
    distribution(
        site,
        "becca-coin-worlds",
        "0.1",
        {"coin": "coin_worlds", "coin_too": "coin_worlds:register_more"},
    )
    distribution(site, "becca-missing-worlds", "0.2", {"missing": "no_such_module"})
    distribution(site, "becca-raising-worlds", "0.3", {"raising": "raising_worlds"})
    distribution(site, "becca-greedy-worlds", "0.4", {"greedy": "greedy_worlds"})
    return site


def test_plugins_are_found_and_broken_ones_skipped_with_a_message(
    site, registry, monkeypatch, caplog
):
    monkeypatch.syspath_prepend(str(site))
    with caplog.at_level(logging.WARNING, logger="worlds"):
        problems = worlds.refresh()
    sources = {entry.name: entry.source for entry in worlds.entries()}
    assert sources["coin"] == "plugin 'coin' (coin_worlds, from becca-coin-worlds 0.1)"
    assert (
        sources["coin_too"]
        == "plugin 'coin_too' (coin_worlds:register_more, from becca-coin-worlds 0.1)"
    )
    with worlds.make("coin") as world:
        assert worlds.check(world, steps=30, bar_ms=50).ok
    messages = [str(problem) for problem in problems]
    assert any(
        m.startswith(
            "skipped plugin 'missing' (no_such_module, from becca-missing-worlds 0.2): ModuleNotFoundError"
        )
        for m in messages
    ), messages
    assert any(
        "plugin 'raising'" in m and "ImportError: needs the package 'nothing'" in m
        for m in messages
    ), messages
    assert any(
        "plugin 'greedy'" in m and "world 'mural' is already registered by worlds.mural.mural" in m
        for m in messages
    ), messages
    # What the clashing plugin registered before failing is withdrawn; the built-in mural is untouched.
    assert "coin_spare" not in sources and sources["mural"] == "worlds"
    assert len(problems) == 3 and worlds.load_problems() == problems
    assert (
        sum("becca worlds: skipped plugin" in record.getMessage() for record in caplog.records) == 3
    )
    with pytest.raises(ValueError, match=r"unknown world 'coins'; .*skipped plugin 'missing'"):
        worlds.make("coins")


@pytest.mark.slow
def test_becca_worlds_lists_plugins_with_their_source_and_the_skipped_ones(site):
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in (worlds.WORLDS_DIR_VARIABLE, worlds.WORLD_MODULES_VARIABLE)
    }
    env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    done = subprocess.run(
        [sys.executable, "-m", "testbed.cli", "worlds"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=site,
    )
    assert done.returncode == 0, done.stderr
    (line,) = [line for line in done.stdout.splitlines() if line.startswith("coin ")]
    assert (
        "plugin 'coin' (coin_worlds, from becca-coin-worlds 0.1)" in line
        and "guess the coin" in line
    )
    assert (
        "(skipped plugin 'raising' (raising_worlds, from becca-raising-worlds 0.3): ImportError"
        in done.stdout
    )
    assert "becca worlds: skipped plugin 'missing'" in done.stderr  # the logged warning
    assert any(
        line.startswith("mural ") and "worlds.mural" in line for line in done.stdout.splitlines()
    )


def test_world_modules_variable_and_world_directories(tmp_path, registry, monkeypatch):
    site = tmp_path / "site"
    site.mkdir()
    (site / "extra_worlds.py").write_text(DEMO.format(name="extra"))
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv(worlds.WORLD_MODULES_VARIABLE, "extra_worlds, absent_worlds")
    shelf = tmp_path / "shelf"
    shelf.mkdir()
    (shelf / "shelf_coin.py").write_text(DEMO.format(name="shelf_coin"))
    (shelf / "typo.py").write_text("def broken(:\n")
    (shelf / "test_shelf_coin.py").write_text("raise RuntimeError('a test file is not a world')\n")
    (shelf / "_helpers.py").write_text("raise RuntimeError('a private file is not a world')\n")
    monkeypatch.setenv(
        worlds.WORLDS_DIR_VARIABLE, os.pathsep.join([str(shelf), str(tmp_path / "nowhere")])
    )
    problems = [str(problem) for problem in worlds.refresh()]
    sources = {entry.name: entry.source for entry in worlds.entries()}
    assert sources["extra"] == f"module 'extra_worlds' (from {worlds.WORLD_MODULES_VARIABLE})"
    assert sources["shelf_coin"] == f"file {str(shelf / 'shelf_coin.py')!r}"
    assert worlds.make("shelf_coin").reset(seed=0).shape == (2,)
    assert any("module 'absent_worlds'" in p and "ModuleNotFoundError" in p for p in problems), (
        problems
    )
    assert any(f"file {str(shelf / 'typo.py')!r}: SyntaxError" in p for p in problems), problems
    assert any("nowhere" in p and "no such directory" in p for p in problems), problems
    assert len(problems) == 3, problems  # test_ and _ files are not loaded


def test_load_file_is_idempotent_and_refuses_a_second_file_of_the_same_name(tmp_path, registry):
    first, second = tmp_path / "a" / "samename.py", tmp_path / "b" / "samename.py"
    for path in (first, second):
        path.parent.mkdir()
        path.write_text(DEMO.format(name="samename"))
    module = worlds.load_file(first)
    assert worlds.load_file(first) is module and "samename" in worlds.available()
    with pytest.raises(
        ValueError, match=r"samename.py': a world module named 'samename' was already loaded from"
    ):
        worlds.load_file(second)
    with pytest.raises(ValueError, match=r"missing.py': no such Python file"):
        worlds.load_file(tmp_path / "missing.py")
    broken = tmp_path / "halfway.py"
    broken.write_text(
        textwrap.dedent("""
        import worlds
        worlds.register("halfway", "registered, then the module fails")(lambda: None)
        raise RuntimeError("late failure")
    """)
    )
    with pytest.raises(RuntimeError, match="late failure"):
        worlds.load_file(broken)
    assert (
        "halfway" not in worlds.available()
        and f"{worlds.registry.FILE_PACKAGE}.halfway" not in sys.modules
    )
