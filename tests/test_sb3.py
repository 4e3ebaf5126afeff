"""stable-baselines3 with pip's torch (and so triton) on BECCA's worlds, in processes that render.

Triton's bundled LLVM crashed the process (SIGSEGV) when it loaded after Mesa's libLLVM,
which EGL and OSMesa load with their first context (worlds/render.py). Each case runs in
a child process, so a crash fails the test rather than ending the suite. Needs the
``ppo`` extra (in ``dev``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from worlds import render

ROOT = Path(__file__).resolve().parents[1]


def run_python(code: str, timeout: float = 240) -> subprocess.CompletedProcess:
    """Run ``code`` in a child with the offscreen backend set, as dm_control needs it before import."""
    backend = render.ensure_backend()
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        check=False,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env={**os.environ, "MUJOCO_GL": backend, "PYTHONFAULTHANDLER": "1"},
    )
    assert done.returncode == 0, (done.returncode, done.stderr[-3000:])
    return done


@pytest.mark.slow
def test_the_example_trains_ppo_on_the_mural():
    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "sb3_mural.py"), "--steps", "512"],
        check=False,
        capture_output=True,
        text=True,
        timeout=240,
        cwd=ROOT,
    )
    assert done.returncode == 0, (done.returncode, done.stderr[-3000:])
    assert done.stdout.startswith("PPO after 512 steps: mean reward")


@pytest.mark.slow
def test_ppo_learns_after_a_render_with_triton_loaded():
    done = run_python(
        """
        import json, sys
        import gymnasium
        import numpy as np
        import worlds  # loads triton before any world loads Mesa's LLVM
        env = gymnasium.make("becca/mural-v0", render_mode="rgb_array")
        env.reset(seed=0)
        frame = env.render()
        from stable_baselines3 import PPO
        import torch._dynamo  # what imports triton inside torch
        model = PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=2, seed=0, verbose=0)
        model.learn(total_timesteps=256)
        observation, _ = env.reset(seed=1)
        action, _ = model.predict(observation, deterministic=True)
        print(json.dumps({"frame_std": float(frame.std()), "action": int(action),
                          "steps": int(model.num_timesteps), "triton": "triton" in sys.modules}))
        """
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["frame_std"] > 1.0  # a real rendered frame
    assert result["steps"] == 256 and 0 <= result["action"] < 9
    assert result["triton"]  # torch has its triton here, loaded before Mesa


@pytest.mark.slow
@pytest.mark.parametrize(
    "imports",
    [
        "from dm_control import suite; import worlds",  # Mesa's LLVM before worlds is imported
        "import worlds; from dm_control import suite",  # and after, not through a world
    ],
)
def test_triton_after_mesa_is_refused_in_one_line_and_ppo_runs_without_it(imports):
    done = run_python(
        f"""
        import json
        {imports}
        import gymnasium
        try:
            import triton
            message = None
        except ImportError as error:
            message = str(error)
        env = gymnasium.make("becca/mural-v0")
        env.reset(seed=0)
        env.step(1)
        from stable_baselines3 import PPO
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, verbose=0)
        model.learn(total_timesteps=128)
        print(json.dumps({{"message": message, "steps": int(model.num_timesteps)}}))
        """
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["steps"] == 128
    message = result["message"]
    assert message is not None and "\n" not in message
    assert "Mesa's libLLVM" in message and "import worlds (or triton) before dm_control" in message


@pytest.mark.slow
def test_importing_worlds_alone_leaves_triton_unloaded():
    done = run_python(
        """
        import sys
        import worlds
        worlds.make("grid_1D").reset(seed=0)  # a world that does not render
        print("triton" in sys.modules)
        """
    )
    assert done.stdout.strip() == "False"
