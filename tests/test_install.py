"""An agent-only install: `pip install .` (no extras) into a fresh venv gives a working
becca.Agent, with numpy as the only third-party package installed and imported."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

CHECK = """
import json, sys
import numpy as np
import becca

agent = becca.Agent(6, 2, seed=0)
rng = np.random.default_rng(0)
actions = [agent.step(rng.random(6), float(rng.uniform(-1, 1))) for _ in range(200)]
third_party = sorted(
    {name.split(".")[0] for name in sys.modules}
    - set(sys.stdlib_module_names) - {"becca", "__main__"}
    - {"cython_runtime"}  # a module object numpy's compiled (Cython) parts create, not a package
    - {name for name in sys.modules if name.startswith("_")}  # private helpers (_distutils_hack)
)
print(json.dumps({"third_party": third_party, "file": becca.__file__,
                  "shape": list(actions[-1].shape), "steps": agent.summary()["steps"]}))
"""


@pytest.mark.slow
def test_pip_install_without_extras_gives_the_agent_with_numpy_alone(tmp_path):
    # Install from a copy of what the package is built from, so the checkout stays clean.
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(REPO / name, source / name)
    for package in ("becca", "worlds", "testbed"):
        shutil.copytree(
            REPO / package, source / package, ignore=shutil.ignore_patterns("__pycache__")
        )
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    subprocess.run(
        [str(python), "-m", "pip", "install", "-q", str(source)],
        check=True,
        env=env,
        cwd=tmp_path,
        timeout=240,
    )
    listed = subprocess.run(
        [str(python), "-m", "pip", "list", "--format=json"],
        check=True, env=env, cwd=tmp_path, capture_output=True, text=True,
    )  # fmt: skip
    installed = {d["name"].lower() for d in json.loads(listed.stdout)}
    assert installed - {"pip", "setuptools", "wheel"} == {"becca-testbed", "numpy"}

    done = subprocess.run(
        [str(python), "-c", CHECK],
        check=True,
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    report = json.loads(done.stdout)
    assert report["third_party"] == ["numpy"]
    assert report["file"].startswith(str(env_dir)), "the installed copy was imported"
    assert report["shape"] == [2] and report["steps"] == 200
    # The worlds are installed but not their dependencies (the extra `worlds`): MuJoCo is absent.
    missing = subprocess.run(
        [str(python), "-c", "import mujoco"], env=env, cwd=tmp_path, capture_output=True, text=True
    )
    assert missing.returncode != 0 and "ModuleNotFoundError" in missing.stderr
