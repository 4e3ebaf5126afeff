"""Faults and hostile input: agent files built to exhaust memory or break the agent later,
plugins that end the program from their import, bad calls to worlds and to the agent."""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

import becca
import worlds
from becca import Agent

ROOT = Path(__file__).resolve().parents[1]


# --- Agent files -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def agent_file(tmp_path_factory) -> Path:
    """A real agent file: BECCA after 2,000 steps of grid_2D (features and pairs made)."""
    path = tmp_path_factory.mktemp("agent") / "agent.npz"
    world = worlds.make("grid_2D")
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    becca.run(agent, world, 2000, seed=0)
    assert agent.n_features > 0 and agent.n_pairs > 0
    agent.save(path)
    return path


def _members(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as archive:
        return {name: archive[name] for name in archive.files}


def _write(path: Path, members: dict[str, np.ndarray | bytes]) -> Path:
    """An .npz of ``members``: arrays are written as .npy, bytes as they are."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, value in members.items():
            if isinstance(value, bytes):
                archive.writestr(name + ".npy", value)
            else:
                buffer = io.BytesIO()
                np.lib.format.write_array(buffer, np.asarray(value), allow_pickle=False)
                archive.writestr(name + ".npy", buffer.getvalue())
    return path


def _with(agent_file: Path, path: Path, meta: dict | None = None, **arrays) -> Path:
    members = _members(agent_file)
    if meta is not None:
        members["meta"] = np.array(json.dumps({**json.loads(str(members["meta"])), **meta}))
    members.update({k.replace("__", "."): v for k, v in arrays.items()})
    return _write(path, members)


def _peak_bytes(call) -> int:
    tracemalloc.start()
    try:
        call()
    except ValueError:
        pass
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


@pytest.mark.slow
def test_a_zip_bomb_is_refused_from_the_archive_directory_before_decompressing(
    agent_file, tmp_path
):
    """A 256 MB member of zeros compresses to a quarter of a megabyte; the loader reads its
    declared size from the zip directory and refuses it without inflating it."""
    bomb = tmp_path / "bomb.npz"
    members = _members(agent_file)
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, value in members.items():
            if name == "rl.cause_working_memory":
                rows = 2**28 // (4 * value.shape[1])
                header = io.BytesIO()
                np.lib.format.write_array_header_1_0(
                    header,
                    {"descr": "<f4", "fortran_order": False, "shape": (rows, value.shape[1])},
                )
                with archive.open(name + ".npy", "w", force_zip64=True) as f:
                    f.write(header.getvalue())
                    zeros = bytes(2**20)
                    for _ in range(rows * value.shape[1] * 4 // 2**20):
                        f.write(zeros)
            else:
                buffer = io.BytesIO()
                np.lib.format.write_array(buffer, value)
                archive.writestr(name + ".npy", buffer.getvalue())
    assert bomb.stat().st_size < 2**21
    with pytest.raises(ValueError, match=r"bomb.npz: agent file field 'rl.cause_working_memory'"):
        Agent.load(bomb)
    assert _peak_bytes(lambda: Agent.load(bomb)) < 2**25


@pytest.mark.slow
def test_metadata_sizes_are_capped_before_allocating(agent_file, tmp_path):
    """An 18 KB file whose config says max_features=20000 would allocate 3.2 GB: refused at once."""
    config = json.loads(str(_members(agent_file)["meta"]))["config"]
    huge = _with(
        agent_file, tmp_path / "huge.npz", meta={"config": {**config, "max_features": 20_000}}
    )
    with pytest.raises(
        ValueError,
        match=r"huge.npz: agent file field 'config.max_features' is 20000, more than the format's limit",
    ):
        Agent.load(huge)
    big = _with(
        agent_file,
        tmp_path / "big.npz",
        meta={"config": {**config, "max_features": 9_000}, "n_observations": 9_000},
    )
    with pytest.raises(
        ValueError,
        match=r"big.npz: agent file field 'config.max_features' makes an agent of \d+ MiB",
    ):
        Agent.load(big)
    wide = _with(agent_file, tmp_path / "wide.npz", meta={"n_observations": 10**9})
    with pytest.raises(
        ValueError, match=r"wide.npz: agent file field 'n_observations' is 1000000000, more than"
    ):
        Agent.load(wide)
    for path in (huge, big, wide):
        assert _peak_bytes(lambda path=path: Agent.load(path)) < 2**24


@pytest.mark.slow
def test_a_header_declaring_a_vast_shape_is_refused_without_a_memory_error(agent_file, tmp_path):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    )
    vast = _with(agent_file, tmp_path / "vast.npz", rl__count=header.getvalue())
    with pytest.raises(
        ValueError, match=r"vast.npz: agent file field 'rl.count' declares \d+ bytes in the archive"
    ):
        Agent.load(vast)
    for shape in [(-1, -1), (-2, -3), (-1, 0)]:
        header = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            header, {"descr": "<f4", "fortran_order": False, "shape": shape}
        )
        negative = _with(
            agent_file,
            tmp_path / "negative.npz",
            rl__reward_map=header.getvalue() + bytes(4 * abs(np.prod(shape))),
        )
        with pytest.raises(
            ValueError,
            match=rf"negative.npz: agent file field 'rl.reward_map' declares the shape {re.escape(str(shape))}, expected no negative dimension",
        ):
            Agent.load(negative)
    meta_bomb = _with(agent_file, tmp_path / "meta.npz", meta={"pad": "x" * 2**21})
    with pytest.raises(
        ValueError, match=r"meta.npz: agent file field 'meta' declares \d+ bytes, more than"
    ):
        Agent.load(meta_bomb)


@pytest.mark.parametrize(
    "arrays, message",
    [
        (
            {"rl__reward_map": np.full(725, np.nan)},
            r"'rl.reward_map' has a non-finite value \(nan\)",
        ),
        ({"fc__coactivity": None}, r"'fc.coactivity' has a non-finite value \(inf\)"),
        ({"rl__effect": None}, r"'rl.effect' has 1000000 at index 0, expected 0 to"),
        (
            {"action": np.zeros(3)},
            r"'action' is float64 of shape \(3,\), expected floats of shape \(8,\)",
        ),
        (
            {"rl__reward_map": np.zeros(10)},
            r"'rl.reward_map' is float64 of shape \(10,\), expected floats of shape \(725,\)",
        ),
        ({"rl__cause_action": None}, r"'rl.cause_action' has 8 at index 0, expected -1 to 7"),
        ({"fc__steps": np.array(2001)}, r"'fc.steps' has 2001 at index 0, expected 2000 to 2000"),
        ({"fc__group_sizes": None}, r"'fc.group_sizes' is \[[\d, ]+\], the inputs' groups count"),
        (
            {"rl__scalars": np.array([0, 1, 5000, 0, 0])},
            r"'rl.scalars' has 5000 at index 2, expected -1 to",
        ),
        (
            {"fc__features": lambda m: np.zeros((len(m["fc.features"]) + 1, 34), np.float32)},
            r"'fc.coactivity' is float32 of shape",
        ),
        (
            {"rl__value": lambda m: np.array(["a"] * len(m["rl.count"]))},
            r"'rl.value' is <U1 of shape \(\d+,\), expected floats",
        ),
        ({"world__x": np.ones(2)}, None),
        (
            {"world__attr.position": np.array(np.nan)},
            r"'world.attr.position' has a non-finite value \(nan\)",
        ),
        (
            {"world__physics": np.array([0.0, np.inf])},
            r"'world.physics' has a non-finite value \(inf\) at flat index 1",
        ),
        ({"stray": np.ones(2)}, r"'stray' is not part of a BECCA agent file"),
    ],
)
def test_the_state_is_checked_whole_at_load(agent_file, tmp_path, arrays, message):
    """Shapes against the config, finite values, indices in range, and the parts against each
    other: what loads then runs."""
    members = _members(agent_file)
    fixed = {}
    for key, value in arrays.items():
        name = key.replace("__", ".")
        if callable(value):  # made to fit the real file
            value = value(members)
        elif value is None:  # a change to the real array
            value = members[name].copy()
            if name == "fc.coactivity":
                value[0, 0] = np.inf
            elif name == "rl.effect":
                value[0] = 10**6
            elif name == "rl.cause_action":
                value[0] = 8
            elif name == "fc.group_sizes":
                value[0] += 1
        fixed[key] = value
    path = _with(agent_file, tmp_path / "bad.npz", **fixed)
    if message is None:
        assert Agent.load(path).world_state["x"].tolist() == [1.0, 1.0]
        return
    with pytest.raises(ValueError, match="bad.npz: agent file field " + message):
        Agent.load(path)


@pytest.mark.parametrize("member", ["meta", "rl.cause_working_memory"])
def test_a_damaged_compressed_member_names_the_file_and_the_member(agent_file, tmp_path, member):
    """A member whose deflate stream is broken: zlib's own error ('invalid block type', ...)
    came out as a traceback."""
    data = bytearray(agent_file.read_bytes())
    with zipfile.ZipFile(agent_file) as archive:
        info = archive.getinfo(member + ".npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start : start + info.compress_size] = b"\xff" * info.compress_size
    damaged = tmp_path / "damaged.npz"
    damaged.write_bytes(bytes(data))
    with pytest.raises(
        ValueError,
        match=rf"damaged.npz: agent file field '{re.escape(member)}' has no valid .npy header "
        r"\(Error -3 while decompressing data",
    ):
        Agent.load(damaged)


@pytest.mark.slow
def test_loading_takes_no_more_memory_than_the_agent_and_a_little(tmp_path):
    """4,000 observations: the coactivity (n x n, 64 MB in the file) is most of the state. It
    is read straight into the agent's own array, so the peak is the state plus a few MiB
    (it was the state plus every member, 1.7 times the state for 14,000 observations)."""
    from becca.agent_file import MAX_STATE_BYTES, state_bytes

    agent = Agent(4000, 8, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        agent.step((rng.random(4000) < 0.1).astype(float), 0.0)
    path = tmp_path / "wide.npz"
    agent.save(path)
    state = state_bytes(4000, 8, agent.config)
    assert state < MAX_STATE_BYTES
    loaded = []
    peak = _peak_bytes(lambda: loaded.append(Agent.load(path)))
    assert peak < state + 2**25, (peak / 2**20, state / 2**20)
    n = agent.feature_creator.n_sensed + agent.feature_creator.n_features
    np.testing.assert_array_equal(
        loaded[0].feature_creator.coactivity[:n, :n], agent.feature_creator.coactivity[:n, :n]
    )
    assert loaded[0].feature_creator.coactivity[:n, :n].any()


def test_a_file_that_is_not_an_npz_gets_our_message(tmp_path):
    text = tmp_path / "notes.npz"
    text.write_bytes(b"\x93NUMPY not really" + bytes(100))
    with pytest.raises(
        ValueError, match=r"notes.npz: not a BECCA agent file \(expected an .npz archive"
    ) as error:
        Agent.load(text)
    assert "allow_pickle" not in str(error.value)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, meta=np.array([{"format": "becca-agent"}], dtype=object))
    with pytest.raises(
        ValueError, match=r"pickled.npz: agent file field 'meta' holds Python objects"
    ):
        Agent.load(pickled)


@pytest.mark.timeout(60)
@pytest.mark.parametrize(
    "target, kind",
    [
        ("/dev/zero", "a character device"),
        ("/dev/urandom", "a character device"),
        ("link", r"\(a link to /dev/zero\): a character device"),
        ("fifo", "a FIFO"),
        ("directory", "a directory"),
    ],
)
def test_loading_a_device_fifo_or_directory_is_refused_without_reading_it(tmp_path, target, kind):
    """/dev/zero would be read to no end (zipfile looks for the archive's end record) and a
    FIFO would block: both are refused from the opened file's status, after links, by
    Agent.load and logs.read alike."""
    from testbed import logs

    path = {"link": tmp_path / "agent.npz", "fifo": tmp_path / "fifo", "directory": tmp_path}.get(
        target, Path(target)
    )
    if target == "link":
        path.symlink_to("/dev/zero")
    elif target == "fifo":
        os.mkfifo(path)
    message = rf"{re.escape(str(path))}:? {kind}, not a regular file"
    with pytest.raises(ValueError, match=message + "; the agent file must be a regular file"):
        Agent.load(path)
    assert _peak_bytes(lambda: Agent.load(path)) < 2**24
    with pytest.raises(ValueError, match=message + "; the log must be a regular file"):
        logs.read(path)


def test_the_file_records_the_world_it_was_trained_in(agent_file):
    assert Agent.load(agent_file).trained_in == {
        "name": "grid_2D",
        "n_observations": 25,
        "n_actions": 8,
    }


def test_saving_over_a_special_file_is_refused_and_stale_temporaries_are_removed(tmp_path):
    agent = Agent(3, 2, seed=0)
    for target in (Path("/dev/null"), tmp_path):
        with pytest.raises(
            ValueError, match="is (not a regular file|a directory); only a regular file is replaced"
        ):
            agent.save(target)
    assert Path("/dev/null").is_char_device()
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="fifo' is not a regular file"):
        agent.save(fifo)
    path = tmp_path / "agent.npz"
    agent.save(path)
    # A save killed midway left its temporary file; one of a running writer is not touched.
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    stale = tmp_path / f"agent.npz.{int(dead.stdout)}.abcdefgh.tmp"
    stale.write_bytes(bytes(1000))
    live = tmp_path / f"agent.npz.{os.getppid()}.abcdefgh.tmp"
    live.write_bytes(bytes(10))
    agent.save(path)
    assert not stale.exists() and live.exists()
    assert Agent.load(path).n_observations == 3


def test_stale_snapshot_directories_of_killed_processes_are_removed(tmp_path):
    """A kill during the recorder's final snapshot leaves becca-snapshot-PID-*; the next
    recording removes those of processes that have gone, and leaves a running one's."""
    import tempfile

    from testbed import logs

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    root = Path(tempfile.gettempdir())
    stale = root / f"becca-snapshot-{int(dead.stdout)}-abcdefgh"
    live = root / f"becca-snapshot-{os.getppid()}-abcdefgh"
    for directory in (stale, live):
        directory.mkdir(exist_ok=True)
        (directory / "agent").write_bytes(bytes(1000))
    try:
        world = worlds.make("grid_1D")
        agent = Agent(world.n_observations, world.n_actions, seed=0)
        becca.run(agent, world, 20, seed=0, callbacks=[logs.Recorder(tmp_path / "a.mcap")])
        assert not stale.exists() and live.exists()
        assert not list(root.glob(f"becca-snapshot-{os.getpid()}-*"))  # its own went at once
    finally:
        for directory in (stale, live):
            if directory.exists():
                (directory / "agent").unlink()
                directory.rmdir()


# --- Bad calls -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "observation",
    [["0.5"] * 5, np.full(5, 0.5 + 0.5j), np.full(5, 0.5 + 0j), [0.5, 0.5, 0.5, 0.5, None]],
)
def test_agent_step_refuses_values_that_are_not_real_numbers(observation):
    agent = Agent(5, 2, seed=0)
    with pytest.raises(
        ValueError,
        match=r"Agent.step observation: expected 5 numbers in \[0.0, 1.0\], got a non-numeric value \(dtype",
    ):
        agent.step(observation, 0.0)
    with pytest.raises(ValueError, match="Agent.step reward: expected a number"):
        agent.step(np.full(5, 0.5), np.array(0.5 + 0j))
    assert agent.steps == 0


@pytest.mark.parametrize("name", ["reach", "arm_camera"])
def test_arm_worlds_refuse_bad_actions_seeds_and_steps_after_close(name):
    world = worlds.make(name)
    world.reset(seed=0)
    for value in (2.0, -1.0):
        with pytest.raises(
            ValueError, match=rf"action for world '{name}': element 0 is {value}, outside"
        ):
            world.step(np.full(world.n_actions, value))
    for seed in ("abc", -1, 1.5):
        with pytest.raises(
            ValueError,
            match=rf"{name}.reset seed: expected None or a non-negative integer, got {seed!r}",
        ):
            world.reset(seed=seed)
    world.close()
    with pytest.raises(
        ValueError, match=rf"world '{name}': step after close\(\); make a new world"
    ):
        world.step(np.zeros(world.n_actions))


_CLOSED = [name for name in worlds.available() if not name.endswith(">")] + [
    "gym:CartPole-v1",
    "dmc:reacher-easy",
    "distracted:mural",
    "family:joint",
]


@pytest.mark.parametrize("name", _CLOSED)
def test_every_world_refuses_step_render_and_reset_after_close_with_one_line(name):
    world = worlds.make(name)
    world.reset(seed=0)
    world.step(np.zeros(world.n_actions))
    world.close()
    world.close()  # safe twice
    for call, do in [
        ("step", lambda: world.step(np.zeros(world.n_actions))),
        ("render", world.render),
        ("reset", lambda: world.reset(seed=0)),
    ]:
        if call == "render" and type(world).render is becca.World.render:
            assert world.render() is None  # no frame to give
            continue
        with pytest.raises(ValueError) as error:
            do()
        assert str(error.value) == f"world {name!r}: {call} after close(); make a new world"


_INTERRUPT_WHILE_IMPORTING = """
import importlib.abc, os, signal, sys

class Interrupt(importlib.abc.MetaPathFinder):  # Ctrl-C while testbed.cli's imports run
    def find_spec(self, name, path, target=None):
        if name == "testbed.cli.main":
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, Interrupt())
sys.argv[0] = "becca"  # as the console script runs
from testbed.cli import main
sys.exit(main())
"""


def test_ctrl_c_while_the_command_starts_exits_130_without_a_traceback():
    done = subprocess.run(
        [sys.executable, "-c", _INTERRUPT_WHILE_IMPORTING, "run", "grid_1D", "--steps", "5"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert (done.returncode, done.stderr, done.stdout) == (130, "becca: interrupted\n", "")


@pytest.mark.slow
def test_seed_minus_one_names_the_option():
    done = subprocess.run(
        [sys.executable, "-m", "testbed.cli", "run", "grid_1D", "--seed", "-1"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "becca: error: argument --seed: expected a non-negative integer, got '-1' (see 'becca run --help')"
    )


# --- Plugins ---------------------------------------------------------------------------------------


@pytest.mark.slow
def test_plugins_that_exit_interrupt_or_take_a_prefix_are_skipped_and_listed(tmp_path):
    from test_plugins import DEMO, distribution

    site = tmp_path / "site"
    site.mkdir()
    (site / "coin_worlds.py").write_text(DEMO.format(name="coin"))
    (site / "exiting_worlds.py").write_text("import sys\nsys.exit('no display')\n")
    (site / "interrupting_worlds.py").write_text("raise KeyboardInterrupt\n")
    (site / "prefix_worlds.py").write_text(
        "import worlds\n@worlds.register_prefix('gym', 'my gym')\ndef mine(rest):\n    raise SystemExit\n"
    )
    distribution(site, "becca-coin-worlds", "0.1", {"coin": "coin_worlds"})
    distribution(site, "becca-exiting-worlds", "0.1", {"exiting": "exiting_worlds"})
    distribution(site, "becca-interrupting-worlds", "0.1", {"interrupting": "interrupting_worlds"})
    distribution(site, "becca-prefix-worlds", "0.1", {"prefix": "prefix_worlds"})
    env = {k: v for k, v in os.environ.items() if not k.startswith("BECCA_WORLD")}
    env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    done = subprocess.run(
        [sys.executable, "-m", "testbed.cli", "worlds"],
        capture_output=True,
        text=True,
        env=env,
        cwd=site,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert any(line.startswith("coin ") for line in lines)
    assert any(line.startswith("gym:<name> ") and "worlds.gym_adapter" in line for line in lines)
    skipped = "\n".join(line for line in lines if line.startswith("(skipped"))
    assert (
        "plugin 'exiting' (exiting_worlds, from becca-exiting-worlds 0.1): SystemExit: no display"
        in skipped
    )
    assert (
        "plugin 'interrupting' (interrupting_worlds, from becca-interrupting-worlds 0.1): KeyboardInterrupt"
        in skipped
    )
    assert (
        "plugin 'prefix' (prefix_worlds, from becca-prefix-worlds 0.1): ValueError: world prefix 'gym:' is already registered by worlds.gym_adapter"
        in skipped
    ), skipped


def test_resume_in_another_world_of_the_same_sizes_needs_force(tmp_path, capsys):
    from testbed.cli import main

    saved = tmp_path / "agent.npz"
    assert (
        main(["run", "grid_1D", "--steps", "50", "--seed", "0", "--quiet", "--save", str(saved)])
        == 0
    )
    capsys.readouterr()
    status = main(["run", "grid_1D_delay", "--steps", "50", "--quiet", "--resume", str(saved)])
    err = capsys.readouterr().err
    assert status == 2 and "the agent was trained in world 'grid_1D', not 'grid_1D_delay'" in err
    assert "pass --force" in err
    status = main(
        ["run", "grid_1D_delay", "--steps", "50", "--quiet", "--resume", str(saved), "--force"]
    )
    err = capsys.readouterr().err
    assert status == 0 and "warning: --resume" in err and "now runs in 'grid_1D_delay'" in err


# --- Signals ---------------------------------------------------------------------------------------

# Kill times (seconds after the run's log appears), drawn once from a seeded generator.
_KILL_AFTER = np.random.default_rng(16).uniform(0.1, 1.2, size=7).round(2).tolist()
_TRIALS = [("SIGINT", t) for t in _KILL_AFTER[:3]] + [("SIGTERM", t) for t in _KILL_AFTER[3:5]]


def _start_run(tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, Path, Path]:
    save, record = tmp_path / "s.npz", tmp_path / "s.mcap"
    argv = [sys.executable, "-m", "testbed.cli", "run", "grid_2D", "--steps", "200000", "--quiet"]
    argv += ["--record", str(record), "--force", *extra]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return process, save, record


def _wait_for(path: Path, process: subprocess.Popen) -> None:
    for _ in range(600):
        if path.exists() or process.poll() is not None:
            return
        import time

        time.sleep(0.05)


@pytest.mark.slow
@pytest.mark.parametrize("name, after", _TRIALS)
def test_sigint_and_sigterm_end_at_a_step_boundary_with_log_agent_and_summary_agreeing(
    tmp_path, name, after
):
    import signal
    import time
    import warnings

    from testbed import logs

    process, save, record = _start_run(tmp_path, "--seed", "0", "--save", str(tmp_path / "s.npz"))
    _wait_for(record, process)
    time.sleep(after)
    process.send_signal(getattr(signal, name))
    out, err = process.communicate(timeout=120)
    assert process.returncode == (130 if name == "SIGINT" else 143), err
    (line,) = [line for line in out.splitlines() if line.strip().startswith("steps")]
    steps = int(line.split()[1])
    assert f"{steps} of 200000 (interrupted by {name})" in line
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a log cut short would warn
        episode = logs.read(record)
    assert episode.complete and episode.end["steps"] == steps == len(episode)
    assert episode.end["interrupted"] and episode.steps.tolist() == list(range(steps))
    mean = float(line_value(out, "mean reward"))
    assert episode.rewards.mean() == pytest.approx(mean, abs=5e-5)
    agent = Agent.load(save)  # the load checks the parts against each other
    assert agent.steps == steps == agent.feature_creator.steps
    assert agent.world_state is not None and "run.observation" in agent.world_state
    np.testing.assert_array_equal(agent.world_state["run.observation"], episode.observations[-1])
    np.testing.assert_array_equal(agent.action, episode.actions[-1])


def line_value(out: str, label: str) -> str:
    (line,) = [line for line in out.splitlines() if line.strip().startswith(label)]
    return line.split()[-1]


@pytest.mark.slow
@pytest.mark.parametrize("after", _KILL_AFTER[5:])
def test_sigkill_leaves_the_previous_save_intact_and_the_log_readable(tmp_path, after):
    import signal
    import time

    from testbed import logs

    save = tmp_path / "s.npz"
    from testbed.cli import main

    assert (
        main(["run", "grid_2D", "--steps", "300", "--seed", "0", "--quiet", "--save", str(save)])
        == 0
    )
    before = save.read_bytes()
    process, _, record = _start_run(tmp_path, "--resume", str(save), "--save", str(save))
    _wait_for(record, process)
    time.sleep(after)
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=60)
    assert save.read_bytes() == before and Agent.load(save).steps == 300
    with (
        pytest.warns(RuntimeWarning, match="ends early")
        if record.stat().st_size
        else pytest.raises(ValueError)
    ):
        episode = logs.read(record)  # what was written up to the last complete chunk
        assert not episode.complete and episode.steps.tolist() == list(range(len(episode)))


_SECOND_SIGNALS = [
    (name, round(gap, 3))
    for name, gap in zip(
        ["SIGINT", "SIGTERM", "SIGINT", "SIGTERM"],
        np.random.default_rng(43).uniform(0.0, 0.04, size=4),
    )
]


@pytest.mark.slow
@pytest.mark.parametrize("second, gap", _SECOND_SIGNALS)
def test_a_second_signal_during_the_final_save_is_noted_and_the_agent_and_log_are_kept(
    tmp_path, second, gap
):
    """SIGINT, then SIGINT or SIGTERM 0-40 ms later, while the log is finished and the agent
    saved: both are finished all the same, covering the same steps."""
    import signal
    import time

    from testbed import logs

    process, save, record = _start_run(tmp_path, "--seed", "0", "--save", str(tmp_path / "s.npz"))
    _wait_for(record, process)
    time.sleep(0.6)
    process.send_signal(signal.SIGINT)
    time.sleep(gap)
    process.send_signal(getattr(signal, second))
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    if "noted" in err:  # else the run had ended before the second signal came
        # Noted during the final save, or (on a loaded machine, the step under way outlasting
        # the gap) during the last step: either way nothing is cut short.
        assert (
            f"becca: {second} noted: finishing the log and saving the agent first" in err
            or f"becca: {second} noted: the run ends after the step under way" in err
        ), err
    assert save.exists(), (out, err)
    episode = logs.read(record)
    assert episode.complete and Agent.load(save).steps == episode.end["steps"] == len(episode)


def test_the_third_signal_abandons_the_final_save_after_saying_so_and_the_old_file_stays(
    tmp_path, capfd
):
    """Signals sent from inside the run: the first ends it, a second while the run's outputs
    are finished is noted, a third stops the save under way (the file that was there stays).
    Three in a step that hangs stop it there."""
    import signal

    from becca.files import atomic_write
    from testbed.cli.run.signals import RunSignals

    class Send(becca.Callback):
        def __init__(self, at: int, count: int, at_end: bool = False) -> None:
            self.at, self.count, self.at_end = at, count, at_end

        def on_step(self, step, agent, world):
            if step.index == self.at:
                for _ in range(self.count):
                    os.kill(os.getpid(), signal.SIGINT)

        def on_end(self, result, agent, world):
            if self.at_end:
                os.kill(os.getpid(), signal.SIGTERM)

    save = tmp_path / "a.npz"
    Agent(3, 2, seed=0).save(save)
    before = save.read_bytes()
    world = worlds.make("grid_2D")
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    with RunSignals() as boundary:
        first, last = boundary.callbacks()
        result = becca.run(agent, world, 1000, callbacks=[first, Send(99, 1, True), last])
        assert result.steps == 100 and not result.torn and boundary.received == "SIGINT"
        assert (
            "becca: SIGTERM noted: finishing the log and saving the agent" in capfd.readouterr().err
        )
        with pytest.raises(KeyboardInterrupt), atomic_write(save, "agent file") as f:
            f.write(b"half an agent")
            os.kill(os.getpid(), signal.SIGINT)
    err = capfd.readouterr().err
    assert (
        err.startswith("becca: SIGINT again: abandoning the final save and log")
        and save.read_bytes() == before
    )
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

    class Hung(type(world)):
        def step(self, action):
            if agent.steps == 11:  # three Ctrl-C while the world's step runs: the third stops it
                for _ in range(3):
                    os.kill(os.getpid(), signal.SIGINT)
            return super().step(action)

    world.__class__ = Hung
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    with RunSignals() as boundary:
        first, last = boundary.callbacks()
        result = becca.run(agent, world, 1000, seed=0, callbacks=[first, last])
    assert result.torn and result.steps == 10


_UNSHARE = ["unshare", "--user", "--map-root-user", "--mount"]


def _can_mount() -> bool:
    """Whether this machine lets a process mount a tmpfs in namespaces of its own."""
    import shutil

    return bool(shutil.which("unshare")) and (
        subprocess.run([*_UNSHARE, "true"], check=False, capture_output=True).returncode == 0
    )


def _on_a_small_disk(argv: list[str], small: Path, size: int) -> subprocess.CompletedProcess:
    """Run ``argv`` with ``small`` a filesystem of ``size`` bytes (a tmpfs mounted in a user and
    mount namespace of its own); where none can be made, with writes limited to ``size`` bytes a
    file (RLIMIT_FSIZE, which fails a write with EFBIG as a full disk does with ENOSPC)."""
    import resource
    import signal

    small.mkdir()
    if _can_mount():
        unshare = _UNSHARE
        script = f'mount -t tmpfs -o size={size} tmpfs "$0" && exec "$@"'
        return subprocess.run(
            [*unshare, "sh", "-c", script, str(small), *argv],
            capture_output=True,
            text=True,
            check=False,
        )

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))

    return subprocess.run(argv, capture_output=True, text=True, preexec_fn=limit, check=False)


_FULL = r"(No space left on device|File too large)"


@pytest.mark.slow
def test_a_full_disk_under_the_log_ends_the_run_at_a_step_boundary_and_keeps_the_agent(tmp_path):
    """The log on a 256 KiB filesystem, the agent and the plot on a healthy one: the run stops
    when the log's disk is full, saves the agent and the plot for the steps done, prints the
    summary, and names the file that failed (exit status 1)."""
    import warnings

    from testbed import logs

    small, save, plot = tmp_path / "small", tmp_path / "a.npz", tmp_path / "p.png"
    record = small / "run.mcap"
    argv = [sys.executable, "-m", "testbed.cli", "run", "grid_2D", "--steps", "200000", "--seed"]
    argv += ["0", "--quiet", "--record", str(record), "--save", str(save), "--plot", str(plot)]
    done = _on_a_small_disk(argv, small, 2**18)
    assert done.returncode == 1, done.stderr
    (line,) = [line for line in done.stdout.splitlines() if line.strip().startswith("steps")]
    steps = int(
        re.fullmatch(r"\s*steps\s+(\d+) of 200000 \(interrupted by a failed output\)", line)[1]
    )
    assert 100 < steps < 200000
    assert re.fullmatch(
        rf"becca: error: --record '{re.escape(str(record))}': {_FULL} \(after step {steps}; "
        r"the run stopped there, the file unfinished\)",
        done.stderr.splitlines()[-1],
    ), done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert Agent.load(save).steps == steps and plot.stat().st_size > 0
    assert "saved agent     " + str(save) in done.stdout
    if record.exists():  # the tmpfs went with its namespace; under the file limit, the log stays
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert len(logs.read(record)) <= steps


@pytest.mark.slow
def test_a_full_disk_under_the_save_keeps_the_log_and_names_the_file(tmp_path):
    from testbed import logs

    small, record = tmp_path / "small", tmp_path / "run.mcap"
    save = small / "a.npz"
    argv = [sys.executable, "-m", "testbed.cli", "run", "grid_2D", "--steps", "500", "--seed"]
    argv += ["0", "--quiet", "--save", str(save)]
    mount = _can_mount()  # else a file size limit, which would stop the log too: no log
    done = _on_a_small_disk([*argv, "--record", str(record)] if mount else argv, small, 4096)
    assert done.returncode == 1, done.stderr
    assert "  steps           500\n" in done.stdout
    assert "saved agent     not saved: see the error below" in done.stdout
    (line,) = done.stderr.splitlines()
    assert re.fullmatch(
        rf"becca: error: --save '{re.escape(str(save))}': {_FULL} \(not saved; a file there "
        r"keeps what it had\)",
        line,
    ), line
    if mount:
        episode = logs.read(record)
        assert episode.complete and len(episode) == 500


# --- Exact resume ----------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("world, half", [("grid_2D", 400), ("mural", 150)])
def test_save_then_resume_continues_exactly_as_one_run(tmp_path, capsys, world, half):
    """The world's snapshot is saved beside the agent: the two halves earn the rewards of
    one uninterrupted run, step for step."""
    from testbed import logs
    from testbed.cli import main

    def run(*argv):
        assert main(["run", world, "--quiet", *argv]) == 0
        return capsys.readouterr()

    run("--steps", str(2 * half), "--seed", "0", "--record", str(tmp_path / "whole.mcap"))
    out = run(
        "--steps",
        str(half),
        "--seed",
        "0",
        "--save",
        str(tmp_path / "a.npz"),
        "--record",
        str(tmp_path / "first.mcap"),
    ).out
    assert "world state     saved with it: --resume continues exactly" in out
    err = run(
        "--steps",
        str(half),
        "--resume",
        str(tmp_path / "a.npz"),
        "--record",
        str(tmp_path / "second.mcap"),
    ).err
    assert "restarts" not in err
    whole, first, second = (logs.read(tmp_path / f"{n}.mcap") for n in ("whole", "first", "second"))
    np.testing.assert_array_equal(np.concatenate([first.rewards, second.rewards]), whole.rewards)
    np.testing.assert_array_equal(np.concatenate([first.actions, second.actions]), whole.actions)
    assert whole.rewards.std() > 0  # a run that earns different rewards, so the check could fail


@pytest.mark.parametrize(
    "world, attribute, value, message",
    [
        ("grid_1D", "position", np.array([10**12]), "has 1e+12 at index 0, expected 0 to 8"),
        ("grid_2D", "position", np.array([0, 5]), "has 5 at index 1, expected 0 to 4"),
        ("image_1D", "gaze", np.array(-3.0), "has -3 at index 0, expected"),
        (
            "family:continuous",
            "position",
            np.array([0.5, 2.0]),
            "has 2 at index 1, expected 0 to 1",
        ),
    ],
)
def test_a_resumed_world_state_out_of_its_range_is_refused(
    tmp_path, capsys, world, attribute, value, message
):
    """A position of 1e12 saved beside the agent was accepted silently on --resume."""
    from testbed.cli import main

    saved = tmp_path / "a.npz"
    assert (
        main(["run", world, "--steps", "20", "--seed", "0", "--quiet", "--save", str(saved)]) == 0
    )
    capsys.readouterr()
    members = _members(saved)
    assert f"world.attr.{attribute}" in members
    members[f"world.attr.{attribute}"] = value
    _write(saved, members)
    assert main(["run", world, "--steps", "20", "--quiet", "--resume", str(saved)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"snapshot 'attr.{attribute}' {message}" in err, err


def test_a_world_that_cannot_snapshot_says_it_restarts(tmp_path, capsys):
    from testbed.cli import main

    assert not worlds.make("gym:CartPole-v1").can_snapshot
    with pytest.raises(
        NotImplementedError, match="cannot snapshot its state; a resumed run restarts it"
    ):
        worlds.make("gym:CartPole-v1").snapshot()
    save = tmp_path / "a.npz"
    assert (
        main(
            [
                "run",
                "gym:CartPole-v1",
                "--steps",
                "20",
                "--seed",
                "0",
                "--quiet",
                "--save",
                str(save),
            ]
        )
        == 0
    )
    assert "not saved: world 'gym:CartPole-v1' restarts on --resume" in capsys.readouterr().out
    assert main(["run", "gym:CartPole-v1", "--steps", "20", "--quiet", "--resume", str(save)]) == 0
    assert (
        "holds no world state: 'gym:CartPole-v1' restarts from reset(seed)"
        in capsys.readouterr().err
    )


# --- Outputs checked before the first step ---------------------------------------------------------


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--plot", "{tmp}/p.xyz"], "--plot '{tmp}/p.xyz': expected a name ending in"),
        (["--plot", "{tmp}/p"], "--plot '{tmp}/p': expected a name ending in .avif"),
        (["--save", "/proc/agent.npz"], "--save '/proc/agent.npz': cannot write in '/proc'"),
        (["--record", "/proc/run.mcap"], "--record '/proc/run.mcap': cannot write in '/proc'"),
        (
            ["--record", "{tmp}/x.mcap", "--save", "{tmp}/x.mcap", "--force"],
            "--record and --save name the same file",
        ),
        (
            ["--plot", "{tmp}/x.png", "--record", "{tmp}/x.png"],
            "--record '{tmp}/x.png': expected a name ending in .mcap",
        ),
        (["--save", "/dev/null"], "--save '/dev/null' is not a regular file"),
        (["--save", "{tmp}"], "is a directory, expected a file name"),
        (["--steps", "1000000000000"], "--steps 1000000000000: the run's record would take"),
    ],
)
def test_bad_outputs_and_steps_are_refused_before_the_first_step(tmp_path, capsys, argv, message):
    from testbed.cli import main

    argv = [a.format(tmp=tmp_path) for a in argv]
    steps = [] if "--steps" in argv else ["--steps", "5"]
    status = main(["run", "grid_2D", "--quiet", *steps, *argv])
    out, err = capsys.readouterr()
    assert status == 2 and out == "", out  # no step ran: no summary
    assert err.count("\n") == 1 and message.format(tmp=tmp_path) in err, err


@pytest.mark.timeout(60)
def test_paths_that_are_not_files_are_named_for_what_they_are(tmp_path, capsys):
    """A directory, a FIFO or a device is not 'no such file'; a file where a directory
    should be is not 'a directory that does not exist'."""
    from testbed.cli import main

    fifo, afile = tmp_path / "fifo", tmp_path / "existing.npz"
    os.mkfifo(fifo)
    afile.write_bytes(b"x")
    cases = [
        (["report", str(tmp_path)], f"log '{tmp_path}' is a directory, expected a file"),
        (["report", str(fifo)], f"log '{fifo}' is a FIFO, expected a file"),
        (
            ["replay", "/dev/zero", "--video", str(tmp_path / "v.mp4")],
            "log '/dev/zero' is a character device, expected a file",
        ),
        (
            ["run", "grid_1D", "--steps", "5", "--resume", str(tmp_path)],
            f"--resume '{tmp_path}' is a directory, expected a file",
        ),
        (
            ["run", "grid_1D", "--steps", "5", "--record", f"{afile}/x.mcap"],
            f"--record '{afile}/x.mcap': '{afile}' is a file, not a directory",
        ),
        (["sweep", str(fifo)], f"sweep file {fifo}: a FIFO, not a regular file"),
        (
            ["run", "mural", "--steps", "5", "--option", "n_pixels=0"],
            "mural option 'n_pixels': got 0, outside the expected range [2, 20]",
        ),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, (argv, err)


def test_a_resumed_run_says_which_seed_it_uses(tmp_path, capsys):
    """A world restored from the file uses no seed (and --seed is said to be unused); a world
    that restarts uses the seed for its reset alone."""
    from testbed.cli import main

    saved = tmp_path / "a.npz"
    assert (
        main(["run", "grid_1D", "--steps", "30", "--seed", "3", "--quiet", "--save", str(saved)])
        == 0
    )
    capsys.readouterr()
    assert (
        main(["run", "grid_1D", "--steps", "30", "--seed", "5", "--quiet", "--resume", str(saved)])
        == 0
    )
    out, err = capsys.readouterr()
    assert out.splitlines()[0] == (
        f"grid_1D: agent becca, resumed from '{saved}': the agent and the world continue from "
        "their saved state (no seed is used)"
    )
    assert (
        f"becca: note: --seed 5 is not used: --resume continues the agent and the world from '{saved}'"
        in err
    )
    assert "drawn" not in out
    assert (
        main(["run", "grid_1D", "--steps", "30", "--quiet", "--resume", str(saved), "--json"]) == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert summary["seed"] is None and summary["seed_drawn"] is False
    cartpole = tmp_path / "c.npz"
    argv = ["run", "gym:CartPole-v1", "--steps", "20", "--quiet"]
    assert main([*argv, "--seed", "1", "--save", str(cartpole)]) == 0
    capsys.readouterr()
    assert main([*argv, "--seed", "7", "--resume", str(cartpole)]) == 0
    assert capsys.readouterr().out.splitlines()[0] == (
        f"gym:CartPole-v1: agent becca, resumed from '{cartpole}': the agent continues from its "
        "saved state, the world restarts from reset with seed 7"
    )


@pytest.mark.slow
def test_a_signal_in_the_middle_of_a_step_waits_for_its_end_and_a_vast_run_grows_as_it_goes():
    """SIGTERM sent from inside a callback (the middle of step 4999) lets that step finish,
    then the run ends; a run of 10^12 steps requested holds arrays for the steps done."""
    import signal

    class Kill(becca.Callback):
        def on_step(self, step, agent, world):
            if step.index == 4999:
                os.kill(os.getpid(), signal.SIGTERM)

    seen = []

    class Count(becca.Callback):
        def on_step(self, step, agent, world):
            seen.append(step.index)

    world = worlds.make("grid_1D")
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    result = becca.run(agent, world, 10**12, seed=0, callbacks=[Kill(), Count()])
    assert result.interrupted and not result.torn and result.stopped_by == "SIGTERM"
    assert result.steps == 5000 == agent.steps == len(seen) == agent.feature_creator.steps
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # put back after the run


# --- Sweeps ----------------------------------------------------------------------------------------


@pytest.mark.slow
def test_a_vast_sweep_is_refused_before_it_is_expanded(tmp_path):
    from testbed import sweep

    for text, key in [
        ('steps = 100\nseeds = 100000000\nworlds = ["grid_1D"]\n', "seeds"),
        ('steps = {start = 2, stop = 1000000000}\nworlds = ["grid_1D"]\n', "steps"),
        (
            'steps = 10\nworlds = ["grid_1D"]\n[config]\nexploration = {start = 0.0, stop = 1.0, num = 100000000}\n',
            "config.exploration",
        ),
        (
            'steps = 10\nseeds = 1000\nworlds = ["grid_1D"]\n[config]\nexploration = {start = 0.0, stop = 1.0, num = 1000}\n',
            None,
        ),
    ]:
        path = tmp_path / "vast.toml"
        path.write_text(f'name = "vast"\n{text}')
        peak = _peak_bytes(lambda path=path: sweep.load(path))
        with pytest.raises(
            ValueError, match=r"expands to \d+ cells or values, more than the limit of 100000"
        ) as error:
            sweep.load(path)
        assert peak < 2**25 and (key is None or key in str(error.value)), str(error.value)


def test_a_sweep_takes_the_same_step_bounds_as_run(tmp_path, capsys):
    """10^17 steps a run: refused when the file is read, as ``becca run --steps`` refuses it."""
    from testbed import sweep
    from testbed.cli import main

    path = tmp_path / "long.toml"
    path.write_text('name = "long"\nsteps = [100, 100000000000000000]\nworlds = ["grid_1D"]\n')
    with pytest.raises(
        ValueError,
        match=r"key 'steps': 100000000000000000 steps of 'grid_1D': the run's record would take "
        r"\d+ GiB, more than this machine's \d+ GiB of memory; at most \d+ steps here",
    ):
        sweep.load(path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert not (tmp_path / "out").exists()
    assert main(["run", "grid_1D", "--steps", "100000000000000000", "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all("the run's record would take" in line for line in err), err


CONCURRENT = """
name = "concurrent"
steps = 300
seeds = {seeds}
agents = ["becca"]
reference = false
worlds = ["grid_1D", "fruit"]
"""


@pytest.mark.slow
def test_two_sweeps_on_one_directory_keep_every_finished_cell(tmp_path):
    """Seeds 0-3 and 4-7 into one directory at once. The test holds the directory's lock until
    both sweeps are waiting for it (each names the holder), then lets go: both end well, one
    after the other, and the table holds all 16 cells."""
    import time

    from testbed import sweep
    from testbed.sweep.runner import locked

    out = tmp_path / "out"
    out.mkdir()
    processes, errors = [], []
    with locked(out, "held by the test"):
        for name, seeds in (("a", "[0, 1, 2, 3]"), ("b", "[4, 5, 6, 7]")):
            (tmp_path / f"{name}.toml").write_text(CONCURRENT.format(seeds=seeds))
            argv = [sys.executable, "-m", "testbed.cli", "sweep", str(tmp_path / f"{name}.toml")]
            errors.append(tmp_path / f"{name}.err")
            with open(errors[-1], "w") as err:
                processes.append(
                    subprocess.Popen(
                        [*argv, "--out", str(out), "--jobs", "1", "--quiet"],
                        stdout=subprocess.DEVNULL,
                        stderr=err,
                    )
                )
        for _ in range(1200):
            if all("waiting for it to end" in e.read_text() for e in errors):
                break
            time.sleep(0.1)
        for e in errors:
            assert f"is in use by process {os.getpid()} (sweep 'held by the test'" in e.read_text()
        assert not (out / "results.csv").exists()
    assert [p.wait(timeout=300) for p in processes] == [0, 0], [e.read_text() for e in errors]
    assert all("8 cells: 8 run" in e.read_text() for e in errors)
    rows = sweep.read_table(out / "results.csv")
    assert sorted((r["world"], r["seed"]) for r in rows) == sorted(
        (w, s) for w in ("grid_1D", "fruit") for s in range(8)
    )
    assert not list(out.glob("*.tmp"))


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


@pytest.mark.slow
def test_sweep_workers_exit_when_the_sweep_is_killed_before_its_caller_reaps_it(tmp_path):
    """A SIGKILLed sweep stays a zombie until its caller waits for it; its workers, forkserver
    and resource tracker end all the same (a signal to a zombie succeeds, so they must not
    ask that way)."""
    import signal
    import time

    (tmp_path / "long.toml").write_text(
        'name = "long"\nsteps = 10000000\nseeds = 2\nagents = ["random"]\nreference = false\nworlds = ["grid_1D"]\n'
    )
    argv = [sys.executable, "-m", "testbed.cli", "sweep", str(tmp_path / "long.toml")]
    process = subprocess.Popen(argv + ["--out", str(tmp_path / "out"), "--jobs", "2", "--quiet"])
    workers: set[int] = set()
    for _ in range(300):  # until the pool's two workers run
        time.sleep(0.1)
        workers = _descendants(process.pid)
        if len(workers) >= 4:  # the resource tracker, the forkserver and two workers
            break
    assert len(workers) >= 4, workers
    time.sleep(0.5)
    process.send_signal(signal.SIGKILL)
    try:
        for _ in range(100):
            alive = {pid for pid in workers if "Z" not in _state(pid)}
            if not alive:
                break
            time.sleep(0.1)
        assert _state(process.pid) == "Z"  # not reaped while the others were watched
    finally:
        process.wait(timeout=30)
    assert not alive, f"orphaned workers still running: {alive}"


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "Z"


# --- Replay and report: one line for every bad log -------------------------------------------------


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    from testbed.cli import main

    path = tmp_path_factory.mktemp("log") / "run.mcap"
    assert (
        main(["run", "mural", "--steps", "20", "--seed", "0", "--quiet", "--record", str(path)])
        == 0
    )
    return path


def _forged_log(
    path: Path,
    recorded: Path,
    *,
    drop: str | None = None,
    change: dict | None = None,
    foreign: bool = False,
) -> Path:
    """A log with BECCA metadata that lacks ``drop`` or has ``change``, or whose step messages are of another schema."""
    from google.protobuf.timestamp_pb2 import Timestamp
    from mcap_protobuf.writer import Writer

    from testbed import logs
    from testbed.logs.reader import _STEP_TOPICS

    meta = logs.read_metadata(recorded)
    meta.pop(drop, None)
    meta.update(change or {})
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.add_metadata("becca", {k: json.dumps(v) for k, v in meta.items()})
        if foreign:
            for topic in (*_STEP_TOPICS, "/camera"):
                writer.write_message(topic, Timestamp(seconds=1), log_time=1, sequence=0)
        writer.finish()
    return path


@pytest.mark.slow
@pytest.mark.parametrize(
    "forge, message",
    [
        ({"drop": "world"}, "its BECCA metadata has no 'world' (expected a world name)"),
        ({"drop": "n_actions"}, "its BECCA metadata has no 'n_actions'"),
        (
            {"change": {"state_fields": 3}},
            "its BECCA metadata 'state_fields' is 3, expected a list",
        ),
        (
            {"change": {"step_ns": "fast"}},
            "its BECCA metadata 'step_ns' is fast, expected an integer >= 1",
        ),
        (
            {"change": {"camera": [1]}},
            "its BECCA metadata 'camera' is [1], expected null or a table",
        ),
        (
            {"foreign": True},
            "the message on /observation at step 0 is a Timestamp, not what a BECCA log writes there",
        ),
    ],
)
def test_report_and_replay_give_one_line_for_a_log_they_cannot_use(
    tmp_path, capsys, recorded, forge, message
):
    from testbed.cli import main

    log = _forged_log(tmp_path / "forged.mcap", recorded, **forge)
    for argv in (
        ["report", str(log), "--out", str(tmp_path / "r.png")],
        ["replay", str(log), "--video", str(tmp_path / "v.mp4")],
    ):
        status = main(argv)
        err = capsys.readouterr().err
        assert status == 2 and err.count("\n") == 1 and message in err, (argv, err)


def _record_offsets(path: Path) -> list[tuple[int, str]]:
    """(byte offset, record type) of each top-level record of an MCAP file."""
    from mcap.stream_reader import StreamReader

    offsets = []
    with open(path, "rb") as f:
        records = StreamReader(f, emit_chunks=True).records
        while True:
            start = f.tell() or 8
            try:
                offsets.append((start, type(next(records)).__name__))
            except StopIteration:
                return offsets


def _flipped(recorded: Path, path: Path, offset: int, value: int | None = None) -> Path:
    data = bytearray(recorded.read_bytes())
    data[offset] = data[offset] ^ 0x55 if value is None else value
    path.write_bytes(bytes(data))
    return path


@pytest.mark.slow
def test_a_flipped_byte_is_reported_as_corruption_where_it_is(tmp_path, capsys, recorded):
    """Not as a recording cut off: in the metadata record, in a chunk, in the agent snapshot
    (whose CRC the mcap reader skips), each message names the byte where the damaged record
    starts, and the snapshot's names the log and the attachment."""
    from testbed import logs
    from testbed.cli import main

    offsets = _record_offsets(recorded)
    metadata = next(o for o, kind in offsets if kind == "Metadata")
    chunk = next(o for o, kind in offsets if kind == "Chunk")
    attachment = next(o for o, kind in offsets if kind == "Attachment")
    start = _flipped(recorded, tmp_path / "start.mcap", metadata + 60, 0xFF)
    with pytest.raises(
        ValueError,
        match=rf"'{re.escape(str(start))}' is corrupt at byte {metadata} \(UnicodeDecodeError",
    ):
        logs.read(start)
    middle = _flipped(recorded, tmp_path / "middle.mcap", chunk + 100)
    with pytest.warns(
        RuntimeWarning,
        match=rf"is corrupt at byte {chunk} \((CRCValidationError|ZstdError).*read the 0 complete steps before it",
    ):
        assert len(logs.read(middle)) == 0
    snapshot = _flipped(recorded, tmp_path / "snapshot.mcap", attachment + 400)
    assert logs.read(snapshot).complete  # the steps are whole
    status = main(["report", str(snapshot), "--out", str(tmp_path / "r.png")])
    err = capsys.readouterr().err
    assert status == 2 and err == (
        f"becca: error: '{snapshot}': agent snapshot 'snapshot/20/agent' is corrupt at byte "
        f"{attachment} (its data fails its CRC)\n"
    )


def test_report_replay_and_export_refuse_a_log_of_no_steps_alike(tmp_path, capsys):
    from testbed import logs
    from testbed.cli import main

    world = worlds.make("mural")
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    empty = tmp_path / "empty.mcap"
    becca.run(agent, world, 0, seed=0, callbacks=[logs.Recorder(empty)])
    world.close()
    for argv in (
        ["report", str(empty), "--out", str(tmp_path / "r.png")],
        ["replay", str(empty), "--video", str(tmp_path / "v.mp4")],
        ["export", str(empty), "--minari", "becca/empty-v0"],
    ):
        assert main(argv) == 2, argv
        assert capsys.readouterr().err == (
            f"becca: error: '{empty}' holds no steps: none was completed and recorded\n"
        ), argv
    assert not (tmp_path / "r.png").exists() and not (tmp_path / "v.mp4").exists()


def test_a_warning_is_one_line_without_python_source(tmp_path):
    """A log cut short warns: the command line shows it as one line of its own."""
    from testbed import logs
    from testbed.logs.recorder import STEPS_PER_CHUNK

    world = worlds.make("grid_2D")
    agent = Agent(world.n_observations, world.n_actions, seed=0)
    whole, cut = tmp_path / "whole.mcap", tmp_path / "cut.mcap"
    becca.run(agent, world, 3 * STEPS_PER_CHUNK, seed=0, callbacks=[logs.Recorder(whole)])
    cut.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    done = subprocess.run(
        [sys.executable, "-m", "testbed.cli", "report", str(cut), "--out", str(tmp_path / "r.png")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"becca: warning: '{cut}' ends early") and ".py:" not in line


@pytest.mark.slow
def test_replay_refuses_a_video_it_cannot_write_before_reading_the_log(tmp_path, capsys, recorded):
    from testbed.cli import main

    for video, message in [
        (tmp_path / "video", "--video '{}': expected a name ending in .mp4, got no suffix"),
        (Path("/proc/v.mp4"), "--video '{}': cannot write in '/proc'"),
    ]:
        status = main(["replay", str(recorded), "--video", str(video)])
        err = capsys.readouterr().err
        assert status == 2 and err.count("\n") == 1 and message.format(video) in err, err
    status = main(["report", str(recorded), "--out", str(recorded)])
    err = capsys.readouterr().err
    assert status == 2 and "expected a name ending in" in err
    assert main(["replay", str(recorded), "--video", str(tmp_path / "v.mp4")]) == 0


@pytest.mark.slow
def test_sigterm_ends_a_sweep_as_ctrl_c_keeping_the_finished_cells(tmp_path):
    import signal
    import time

    from testbed import sweep

    (tmp_path / "s.toml").write_text(
        'name = "s"\nsteps = [300, 10000000]\nseeds = 2\nagents = ["random"]\nreference = false\nworlds = ["grid_1D"]\n'
    )
    out = tmp_path / "out"
    argv = [
        sys.executable,
        "-m",
        "testbed.cli",
        "sweep",
        str(tmp_path / "s.toml"),
        "--out",
        str(out),
    ]
    process = subprocess.Popen(
        argv + ["--jobs", "1", "--quiet"], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    for _ in range(600):
        time.sleep(0.05)
        if (out / "results.csv").exists() and len(sweep.read_table(out / "results.csv")) == 2:
            break
    time.sleep(0.3)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 143, err  # 128 + SIGTERM, as becca run
    assert (
        "4 cells: 2 run, 0 already done, 0 failed, 2 not run (interrupted: rerun to go on)" in err
    )
    assert [r["steps"] for r in sweep.read_table(out / "results.csv")] == [300, 300]


def test_an_interrupt_inside_a_step_saves_no_torn_agent(tmp_path, capsys, monkeypatch):
    """Ctrl-C that is not held to a boundary (here raised inside the world's step, after the
    agent took its part of the step): the agent is not saved, the previous file stays."""
    from test_cli import Interrupting
    from testbed.cli import main

    worlds.registry._load()
    monkeypatch.setitem(
        worlds.registry._REGISTRY,
        "interrupting",
        worlds.registry.Entry("interrupting", Interrupting, "test", "tests"),
    )
    save = tmp_path / "a.npz"
    assert (
        main(
            ["run", "interrupting", "--steps", "20", "--seed", "0", "--quiet", "--save", str(save)]
        )
        == 0
    )
    before = save.read_bytes()
    capsys.readouterr()
    argv = [
        "run",
        "interrupting",
        "--steps",
        "1000",
        "--quiet",
        "--resume",
        str(save),
        "--save",
        str(save),
    ]
    assert main([*argv, "--option", "at=50"]) == 130
    out = capsys.readouterr().out
    assert "49 of 1000 (interrupted)" in out and "not saved: stopped inside a step" in out
    assert save.read_bytes() == before


def test_the_world_checker_catches_a_snapshot_that_misses_state():
    from worlds.classic.grid import GridWorld

    world = worlds.make("grid_2D")
    assert worlds.check(world, steps=40, bar_ms=1e3).ok

    class Forgetful(type(world)):
        snapshot_attributes = ()  # forgets where the point is

    world.__class__ = Forgetful
    report = worlds.check(world, steps=40, bar_ms=1e3)
    assert isinstance(world, GridWorld) and report.checks_failed() == {"snapshot"}
    assert "the snapshot misses part of its state" in report.format()
