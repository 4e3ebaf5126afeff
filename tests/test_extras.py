"""MuJoCo's Gymnasium tasks run from the worlds extra, and a missing optional module is one line.

A module is made missing the way Python itself reports one: ``sys.modules[name] = None``
in a child process makes every import of it raise ModuleNotFoundError, as when it is not
installed.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import worlds
from worlds.extras import missing_dependency


@pytest.mark.parametrize("env", ["HalfCheetah-v5", "InvertedPendulum-v5", "Ant-v5"])
def test_mujoco_gymnasium_tasks_run_as_worlds(env):
    with worlds.make(f"gym:{env}", warmup=100) as world:
        observations = [world.reset(seed=0)]
        rewards = []
        rng = np.random.default_rng(0)
        for _ in range(30):
            observation, reward = world.step(rng.integers(0, 2, world.n_actions).astype(float))
            observations.append(observation)
            rewards.append(reward)
        observations = np.array(observations)
        assert observations.shape == (31, world.n_observations)
        assert ((observations >= 0) & (observations <= 1)).all()
        assert np.abs(np.diff(observations, axis=0)).sum() > 0  # the body moves
        assert all(-1.0 <= r <= 1.0 for r in rewards)


def run_without(module: str, argv: list[str], cwd) -> subprocess.CompletedProcess:
    """``becca ARGV`` in a child process in which ``module`` cannot be imported."""
    code = textwrap.dedent(
        f"""
        import sys
        sys.modules[{module!r}] = None
        from testbed.cli import main
        sys.exit(main({argv!r}))
        """
    )
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        check=False,
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("module", "argv", "needs", "install"),
    [
        ("imageio", ["run", "gym:HalfCheetah-v5", "--steps", "5"], "gym:HalfCheetah-v5", "worlds"),
        ("minari", ["export", "LOG", "--minari", "x-v0"], "becca export", "minari"),
        ("mcap", ["report", "LOG", "--out", "report.png"], "becca report", "testbed"),
    ],
)
def test_a_missing_optional_module_is_one_line_naming_the_extra(
    tmp_path, module, argv, needs, install
):
    log = tmp_path / "grid.mcap"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "testbed.cli",
            "run",
            "grid_1D",
            "--steps",
            "20",
            "--seed",
            "0",
            "--quiet",
            "--record",
            str(log),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    done = run_without(module, [str(log) if a == "LOG" else a for a in argv], tmp_path)
    assert done.returncode == 2
    assert done.stderr == (
        f"becca: error: {needs} needs the Python module {module!r}, which is not installed; "
        f"install it with: pip install 'becca-testbed[{install}]'\n"
    )


def test_only_a_module_not_found_is_a_missing_dependency():
    assert missing_dependency(ImportError("cannot import name 'x' from 'y'")) is None
    assert missing_dependency(ValueError("no")) is None
    error = ModuleNotFoundError("No module named 'Box2D'", name="Box2D")
    assert missing_dependency(error, "gym:LunarLander-v3") == (
        "gym:LunarLander-v3 needs the Python module 'Box2D', which is not installed; "
        "install it with: pip install 'gymnasium[box2d]'"
    )
    unknown = ModuleNotFoundError("No module named 'zzz'", name="zzz.sub")
    assert missing_dependency(unknown) == "the Python module 'zzz' is not installed"
