"""The built wheel works outside the repository: a fresh venv, the wheel, and the commands a new user runs.

Builds the wheel (``pip wheel --no-deps --no-build-isolation``, with the dev extra's
setuptools), installs it into a new venv, and from a directory outside the checkout runs
``becca run mural``, ``becca new-world w --from mural`` with that world's test, and
``becca check-world mural``: all of them need the textures and scenes, which must come
from the installed package, not from the repository. Then the ecosystem round trips of
docs/ecosystem.md from the wheel: a MuJoCo Gymnasium task, the flat-reward warning and
progress lines, a Minari export and its ``recover_environment()``, PPO after a render,
world options through ``gymnasium.make``, the report as a Figure and the Foxglove layout.

To stay within about a minute, the new venv does not download the dependencies again:
it sees the dev environment's installed packages through a ``.pth`` path entry (so not
the dev environment's editable install of this project, whose import hook only a site
directory's own ``.pth`` files would start), the wheel is installed into it from the
local file only (``--no-index``), and ``pip check`` verifies that every requirement the
wheel declares is met. With ``BECCA_WHEEL_TEST_FULL_INSTALL=1`` the venv gets the
dependencies from the package index instead, as a user's would, with the minari and ppo
extras the round trips need (a few minutes; torch is large).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

from helpers import bash_complete

ROOT = Path(__file__).resolve().parents[1]
# Set to 1 to install the dependencies from the package index rather than from the dev environment.
FULL_INSTALL = "BECCA_WHEEL_TEST_FULL_INSTALL"
# What a copy of the checkout leaves out: environments, caches, outputs, earlier builds.
NOT_SOURCE = (
    ".git",
    ".venv",
    "__pycache__",
    "*.egg-info",
    "build",
    "dist",
    "out",
    ".pytest_cache",
    "*.mcap",
)


# Run in the new venv: every requirement of the extras the commands need is installed.
CHECK_EXTRAS = """
import importlib.metadata as metadata
from packaging.requirements import Requirement
missing = []
for text in metadata.requires("becca-testbed") or []:
    requirement = Requirement(text)
    wanted = requirement.marker is None or any(
        requirement.marker.evaluate({"extra": extra}) for extra in ("worlds", "testbed")
    )
    if not wanted or requirement.name == "becca-testbed":
        continue
    try:
        if metadata.version(requirement.name) not in requirement.specifier:
            missing.append(text)
    except metadata.PackageNotFoundError:
        missing.append(text)
assert not missing, missing
"""


def run(command: list[str], cwd: Path, env: dict[str, str], timeout: float = 600):
    done = subprocess.run(
        command, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, f"{' '.join(command)}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv bin directory, wheel, a working directory outside the repository, environment)."""
    tmp = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "BECCA_WORLDS_DIR")}
    pip = [sys.executable, "-m", "pip"]
    # The sdist from a copy of the checkout (so the build leaves nothing in it), the wheel from the sdist.
    source = tmp / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*NOT_SOURCE))
    build_sdist = "from setuptools import build_meta; print(build_meta.build_sdist('../dist'))"
    sdist = tmp / "dist" / run([sys.executable, "-c", build_sdist], source, env).stdout.split()[-1]
    wheel_from_sdist = ["wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp / "dist")]
    run(pip + wheel_from_sdist + [str(sdist)], tmp, env)
    (wheel,) = (tmp / "dist").glob("becca_testbed-*.whl")
    run([sys.executable, "-m", "venv", "--without-pip", str(tmp / "venv")], tmp, env)
    python = tmp / "venv" / "bin" / "python"
    site = Path(
        run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            tmp,
            env,
        ).stdout.strip()
    )
    if os.environ.get(FULL_INSTALL) == "1":
        # Everything from the package index (pip's cache helps): minutes, not for every run.
        run(
            pip + ["--python", str(python), "install", "-q", f"{wheel}[testbed,minari,ppo]"],
            tmp,
            env,
        )
    else:
        (site / "_dev_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
        install = ["install", "-q", "--no-index", "--no-deps", str(wheel)]
        run(pip + ["--python", str(python)] + install, tmp, env)
    run(pip + ["--python", str(python), "check"], tmp, env)
    # pip check does not look at extras: the testbed extra's requirements must be met too.
    run([str(python), "-c", CHECK_EXTRAS], tmp, env)
    work = tmp / "user"
    work.mkdir()
    env["PATH"] = f"{python.parent}{os.pathsep}{env.get('PATH', '')}"
    return python.parent, wheel, work, env


@pytest.mark.slow
def test_the_sdist_and_the_wheel_hold_the_assets_and_the_type_markers(installed):
    _, wheel, _, _ = installed
    (sdist,) = wheel.parent.glob("becca_testbed-*.tar.gz")
    with tarfile.open(sdist) as archive:
        in_sdist = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    assert {
        "assets/textures/bar.png",
        "assets/scenes/mural.xml",
        "setup.py",
        "docs/authoring-worlds.md",
    } <= in_sdist
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in (
        "worlds/assets/textures/bar.png",
        "worlds/assets/textures/natural.png",
        "worlds/assets/scenes/mural.xml",
        "testbed/templates/mural.py.tmpl",
        "testbed/guides/authoring-worlds.md",
        "testbed/logs/foxglove_layout.json",
        "becca/py.typed",
        "worlds/py.typed",
        "testbed/py.typed",
    ):
        assert name in names, name
    assert not any(name.startswith(("scripts/", "tests/", "assets/")) for name in names)


@pytest.mark.slow
def test_installed_commands_run_outside_the_repository(installed):
    bin_dir, _, work, env = installed
    becca = str(bin_dir / "becca")
    where = run(
        [
            str(bin_dir / "python"),
            "-c",
            "import becca, testbed, worlds, worlds.data as d; "
            "print(d.TEXTURES, worlds.__file__, testbed.__file__, becca.__file__)",
        ],
        work,
        env,
    )
    # Everything from the venv's own site-packages, nothing from the checkout.
    assert where.stdout.count(str(bin_dir.parent)) == 4 and str(ROOT) not in where.stdout
    assert run([becca, "--version"], work, env).stdout.strip() == "becca 0.1.0"

    ran = run([becca, "run", "mural", "--steps", "200", "--quiet", "--seed", "0"], work, env)
    assert "steps           200" in ran.stdout

    made = run([becca, "new-world", "w", "--from", "mural"], work, env)
    # The scaffold's own instructions, as it prints them, work from the wheel: its test runs
    # without pytest, and the guide it points to is installed.
    assert "python becca_worlds/test_w.py" in made.stdout and "--guide" in made.stdout
    tested = run([str(bin_dir / "python"), "becca_worlds/test_w.py"], work, env)
    assert tested.stdout.endswith("3 passed\n")
    guide = run([becca, "new-world", "--guide"], work, env).stdout
    assert guide == (ROOT / "docs" / "authoring-worlds.md").read_text(encoding="utf-8")

    # --doc writes the benchmarks page under the current directory, not into site-packages.
    run(
        [
            becca,
            "bench",
            "--worlds",
            "grid_1D",
            "--agents",
            "random",
            "--seeds",
            "1",
            "--steps",
            "50",
            "--jobs",
            "1",
            "--doc",
        ],
        work,
        env,
    )
    page = (work / "docs" / "benchmarks.md").read_text()
    assert "<!-- BEGIN classic -->" in page and "| grid_1D | random |" in page
    assert (work / "docs" / "figures" / "bench_classic.png").is_file()

    # A generous step-cost bar: this test is about the package, not about the machine's speed.
    checked = run([becca, "check-world", "mural", "--bar", "1000"], work, env)
    assert "OK: no problems found" in checked.stdout


# Run in the wheel's venv: the round trips docs/ecosystem.md promises, on what the wheel installed.
ROUND_TRIPS = """
import json, sys
import gymnasium
import minari
import numpy as np
import worlds  # loads triton (torch's, from the ppo extra) before any world loads Mesa's LLVM
from testbed import logs
from testbed.report import report_figure

env = gymnasium.make("becca/mural-v0", n_pixels=7, render_mode="rgb_array")  # options as keywords
env.reset(seed=0)
frame = env.render()
from stable_baselines3 import PPO
model = PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, verbose=0)
model.learn(total_timesteps=256)  # segfaulted after a render before
dataset = minari.load_dataset("becca/mural-v0")
recovered = dataset.recover_environment()  # raised "env_spec is None" before
(episode,) = list(dataset.iterate_episodes())
print(json.dumps({
    "observation_shape": env.observation_space.shape[0],
    "frame_std": float(frame.std()),
    "ppo_steps": int(model.num_timesteps),
    "recovered_holds_steps": all(recovered.observation_space.contains(o) for o in episode.observations)
    and all(recovered.action_space.contains(a) for a in episode.actions),
    "encoding": dataset.storage.metadata["observation_encoding"],
    "figure": type(report_figure(sys.argv[1])).__name__,
    "layout": logs.FOXGLOVE_LAYOUT.is_file(),
}))
"""


@pytest.mark.slow
def test_ecosystem_round_trips_from_the_wheel(installed, tmp_path):
    bin_dir, _, work, env = installed
    becca = str(bin_dir / "becca")
    env = {**env, "MINARI_DATASETS_PATH": str(tmp_path / "datasets")}
    ran = run([becca, "run", "gym:InvertedPendulum-v5", "--steps", "100", "--quiet"], work, env)
    assert "steps           100" in ran.stdout  # a MuJoCo Gymnasium task, from the worlds extra
    flat = run(
        [becca, "run", "dmc:finger-spin", "--steps", "2000", "--agent", "random", "--seed", "0"],
        work,
        env,
    )
    assert "the reward was 0 on each of the first 2,000 steps" in flat.stderr
    assert "\r" not in flat.stderr and "step 2,000 of 2,000 (100%)" in flat.stderr
    log = str(work / "mural.mcap")
    run([becca, "run", "mural", "--steps", "60", "--quiet", "--record", log, "--force"], work, env)
    run([becca, "export", log, "--minari", "becca/mural-v0"], work, env)
    done = run([str(bin_dir / "python"), "-c", ROUND_TRIPS, log], work, env)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["observation_shape"] == 98 and result["frame_std"] > 1.0
    assert result["ppo_steps"] == 256 and result["recovered_holds_steps"]
    assert result["encoding"].startswith("the observation vector of the BECCA world 'mural'")
    assert result["figure"] == "Figure" and result["layout"]
    # Shell completion, from the wheel's own becca (argcomplete is in the testbed extra).
    register = f"{bin_dir / 'python'} -m argcomplete.scripts.register_python_argcomplete"
    assert bash_complete("becca run mu", work, bin_dir, env, register) == ["mural", "mural_2d"]
