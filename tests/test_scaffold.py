"""becca new-world: the generated world passes its own test and the checker, and runs with becca run."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

import worlds
from testbed import cli, scaffold
from testbed.scaffold import TEMPLATES, class_name

BECCA = [sys.executable, "-m", "testbed.cli"]


def environment(**variables: str) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in (worlds.WORLDS_DIR_VARIABLE, worlds.WORLD_MODULES_VARIABLE)
    }
    return {**env, **variables}


@pytest.mark.slow
def test_generated_worlds_pass_their_own_tests_and_the_checker(tmp_path, registry, capsys):
    names = [f"made_{template}" for template in TEMPLATES]
    for name, template in zip(names, TEMPLATES):
        assert cli.main(["new-world", name, "--from", template, "--dir", str(tmp_path)]) == 0
        out = capsys.readouterr().out
        assert (
            f"wrote {tmp_path / (name + '.py')}" in out
            and f"BECCA_WORLDS_DIR={tmp_path} becca run {name}" in out
        )
        assert (tmp_path / f"{name}.xml").is_file() and (tmp_path / f"test_{name}.py").is_file()
    # Their own tests, in a fresh interpreter, as an author would run them.
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment(),
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"{3 * len(TEMPLATES)} passed" in done.stdout
    # And without pytest, as the command's "next:" line says.
    for name in names:
        done = subprocess.run(
            [sys.executable, str(tmp_path / f"test_{name}.py")],
            capture_output=True,
            text=True,
            timeout=300,
            env=environment(),
            check=False,
        )
        assert done.returncode == 0 and done.stdout.endswith("3 passed\n"), done.stderr
    # The checker, through the command line (a loose step-cost bar: timings are not a test's business).
    for name in names:
        worlds.load_file(tmp_path / f"{name}.py")
        assert cli.main(["check-world", name, "--steps", "40", "--bar", "1000"]) == 0
        assert "OK: no problems found" in capsys.readouterr().out


@pytest.mark.slow
def test_becca_run_finds_the_world_through_the_variable_and_the_default_directory(tmp_path):
    # BECCA_WORLDS_DIR names the directory...
    assert cli.main(["new-world", "railway", "--dir", str(tmp_path / "mine")]) == 0
    record = tmp_path / "run.mcap"
    done = subprocess.run(
        [
            *BECCA,
            "run",
            "railway",
            "--steps",
            "30",
            "--agent",
            "expert",
            "--quiet",
            "--record",
            str(record),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment(BECCA_WORLDS_DIR=str(tmp_path / "mine")),
    )
    assert done.returncode == 0, done.stderr
    assert "railway: agent expert" in done.stdout and record.stat().st_size > 1000
    # ... and ./becca_worlds is found without it; 'becca worlds' says where the world comes from.
    (tmp_path / "mine").rename(tmp_path / "becca_worlds")
    done = subprocess.run(
        [*BECCA, "worlds"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=environment(),
    )
    assert done.returncode == 0, done.stderr
    (line,) = [line for line in done.stdout.splitlines() if line.startswith("railway ")]
    assert str(tmp_path / "becca_worlds" / "railway.py") in line


def test_the_generated_files_read_as_the_world_they_are(tmp_path, registry):
    cli.main(["new-world", "my_tracker", "--from", "mural", "--dir", str(tmp_path)])
    worlds.load_file(tmp_path / "my_tracker.py")
    module = (tmp_path / "my_tracker.py").read_text()
    assert (
        "class MyTrackerWorld(Mural):" in module
        and '@worlds.register("my_tracker"' in module
        and "$" not in module
    )
    scene = (tmp_path / "my_tracker.xml").read_text()
    assert (
        '<mujoco model="my_tracker">' in scene
        and 'shadowsize="0"' in scene
        and "//unnamed" not in scene
    )
    world = worlds.make("my_tracker", resolution=40)
    try:
        assert world.name == "my_tracker" and (world.n_observations, world.n_actions) == (50, 8)
    finally:
        world.close()
    assert class_name("tracker") == "TrackerWorld" and class_name("grid_world") == "GridWorld"


@pytest.mark.parametrize(
    "name, message",
    [
        ("My-World", "expected lower-case letters, digits and '_'"),
        ("9lives", "starting with a letter"),
        ("class", "expected lower-case letters"),
        ("test_thing", "must not start with 'test_'"),
        ("mural", r"world name 'mural' is taken \(by worlds.mural\)"),
        ("numpy", r"world name 'numpy' would shadow the importable module 'numpy' \(/.*numpy/"),
        ("becca", r"would shadow the importable module 'becca'"),
        ("worlds", r"would shadow the importable module 'worlds'"),
        ("json", r"would shadow the importable module 'json' \(the standard library\)"),
        ("con", r"world name 'con' is a device name Windows reserves"),
        ("nul", r"world name 'nul' is a device name Windows reserves"),
        ("lpt1", r"world name 'lpt1' is a device name Windows reserves"),
    ],
)
def test_bad_names_are_refused_and_nothing_is_written(name, message, tmp_path, capsys):
    assert cli.main(["new-world", name, "--dir", str(tmp_path / "out")]) == cli.EXIT_USAGE
    assert re.search(message, capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_existing_files_are_kept_unless_forced(tmp_path, registry, capsys):
    assert cli.main(["new-world", "twice", "--dir", str(tmp_path)]) == 0
    module = tmp_path / "twice.py"
    module.write_text(module.read_text() + "\n# edited\n")
    assert cli.main(["new-world", "twice", "--dir", str(tmp_path)]) == cli.EXIT_USAGE
    assert "already exist; pass --force to overwrite" in capsys.readouterr().err
    assert module.read_text().endswith("# edited\n")
    worlds.load_file(
        module
    )  # the world is registered from these very files: rewriting them is allowed
    assert (
        cli.main(["new-world", "twice", "--dir", str(tmp_path), "--from", "reach", "--force"]) == 0
    )
    assert "(Reach)" in module.read_text()


def test_the_guide_is_printed_and_a_missing_name_is_a_usage_error(capsys):
    assert cli.main(["new-world", "--guide"]) == 0
    assert capsys.readouterr().out == scaffold.guide_path().read_text(encoding="utf-8")
    assert scaffold.guide_path().read_text(encoding="utf-8").startswith("# Authoring a world")
    assert cli.main(["new-world"]) == 2
    assert "needs the NAME of the world" in capsys.readouterr().err


def test_unknown_template_is_a_usage_error(capsys):
    assert cli.main(["new-world", "x", "--from", "nothing"]) == cli.EXIT_USAGE
    assert "invalid choice: 'nothing'" in capsys.readouterr().err
