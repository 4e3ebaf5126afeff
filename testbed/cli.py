"""The ``becca`` command line.

    becca worlds                       list the worlds, what they are and where they come from
    becca run WORLD --steps N ...      run one agent in one world, with a progress bar and a summary
    becca bench [--worlds ...] ...     run worlds x agents x seeds in parallel; table, JSON and plot
    becca sweep FILE [--backend ray]   run a sweep file (worlds, agents, seeds, settings); resumable
    becca new-world NAME [--from T]    write a new world (module, MJCF scene, test) that runs out of the box
    becca check-world WORLD            check a world's shapes, ranges, determinism, expert and step cost
    becca replay LOG --video OUT.mp4   render a recorded run (MCAP) to a video
    becca report LOG [--out PNG]       plot a recorded run (MCAP)
    becca export LOG --minari NAME     write a log (or a directory of logs) as a Minari dataset

Mistakes on the command line (an unknown world, a bad option, a missing file) print
one line to stderr and exit with status 2; every output path is checked before the
first step. ``becca run --json`` and ``becca check-world --json`` print one JSON object
instead of the text summary, for scripts. When stdout is a pipe whose reader has gone
(``becca run ... | head -1``), further output is dropped quietly and the command still
finishes its work (the plot, the saved agent, the recording). A run ended by Ctrl-C or
SIGTERM stops at a step boundary and keeps what it did: the summary, the plot, the saved
agent and the recording cover the same completed steps, and the exit status is 130
(SIGINT) or 143 (SIGTERM). ``--save`` stores the world's state beside the agent where the
world can snapshot it, and ``--resume`` then continues the run exactly; other worlds
restart from ``reset(seed)``, as the command says. ``becca run`` without ``--seed``
draws a seed, prints it and records it, so that ``--seed N`` repeats the run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any, Sequence

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """A mistake on the command line: reported on one line, exit status 2."""


def _version() -> str:
    """The installed distribution's version (``becca-testbed``), else the agent package's."""
    from importlib import metadata

    try:
        return metadata.version("becca-testbed")
    except metadata.PackageNotFoundError:
        from becca import __version__

        return __version__


class _PipeSafeStdout(io.TextIOBase):
    """stdout that, once its reader has gone (``becca run ... | head -1``), drops what follows quietly."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.broken = False

    def writable(self) -> bool:
        return True

    @property
    def closed(self) -> bool:
        return getattr(self.stream, "closed", False)

    def isatty(self) -> bool:
        try:
            return self.stream.isatty()
        except ValueError:  # the stream was closed (e.g. a test's capture, read at exit)
            return False

    def fileno(self) -> int:
        return self.stream.fileno()

    @property
    def encoding(self) -> str:
        return getattr(self.stream, "encoding", "utf-8")

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                self.stream.write(text)
                if "\n" in text:
                    self.stream.flush()  # find a closed pipe now, not at exit
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        self.broken = True
        try:  # so that the interpreter's last flush at exit finds nothing to complain about
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, io.UnsupportedOperation):
            pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line instead of usage + message
        raise UsageError(f"{message} (see '{self.prog} --help')")


def seed_value(text: str) -> int:
    """An ``argparse`` type for ``--seed``: a non-negative integer (argparse names the option in the error)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return value


def parse_value(text: str) -> Any:
    """A command-line literal: ``true``/``false`` -> bool, ``3`` -> int, ``0.5``/``1e-3`` -> float,
    ``[1, 2]`` or ``{"a": 1}`` -> JSON, ``"quoted"`` -> str without the quotes, anything else -> str."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text and text[0] in "[{\"":
        try:
            return json.loads(text)
        except json.JSONDecodeError as error:
            raise UsageError(f"cannot parse {text!r} as JSON: {error.msg}") from None
    return text


def parse_options(pairs: Sequence[str]) -> dict[str, Any]:
    """``["size=5", "noise=0.1"]`` -> ``{"size": 5, "noise": 0.1}`` (values as :func:`parse_value`)."""
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise UsageError(
                f"bad --option {pair!r}: expected name=value, with name a Python identifier"
            )
        if key in options:
            raise UsageError(f"--option {key!r} given twice")
        options[key] = parse_value(value)
    return options


def _writable(
    path: str | None, what: str, *, force: bool = True, suffixes: Sequence[str] = ()
) -> Path | None:
    """Check before a run that ``path`` can be written, so a long run is not lost at the end.

    The directory must exist and be writable, the path must be a regular file or absent
    (never a directory, device or FIFO), and end with one of ``suffixes`` when given.
    """
    if path is None:
        return None
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        found = f"{p.suffix!r}" if p.suffix else "no suffix"
        raise UsageError(
            f"{what} {path!r}: expected a name ending in {', '.join(suffixes)}, got {found}"
        )
    if not p.parent.is_dir():
        raise UsageError(f"{what} {path!r}: directory {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise UsageError(f"{what} {path!r} is a directory, expected a file name")
    if p.exists() and not p.is_file():
        raise UsageError(f"{what} {path!r} is not a regular file; only a regular file is replaced")
    if p.exists() and not force:
        raise UsageError(f"{what} {path!r} already exists; pass --force to overwrite it")
    try:  # the real test: create a file there (access() says yes to root on a read-only mount)
        tempfile.TemporaryFile(dir=p.parent).close()
    except OSError as error:
        raise UsageError(
            f"{what} {path!r}: cannot write in {str(p.parent)!r} ({error.strerror})"
        ) from None
    if p.exists() and not os.access(p, os.W_OK):
        raise UsageError(f"{what} {path!r}: not writable (permission denied)")
    return p


def _distinct(outputs: dict[str, Path | None], inputs: dict[str, str | None]) -> None:
    """``UsageError`` when two outputs, or an output and an input, are the same file."""
    seen: dict[Path, str] = {}
    for what, path in outputs.items():
        if path is None:
            continue
        real = Path(os.path.realpath(path))
        if real in seen:
            raise UsageError(
                f"{what} and {seen[real]} name the same file {str(path)!r}; give each its own"
            )
        seen[real] = what
    for what, path in inputs.items():
        real = None if path is None else Path(os.path.realpath(path))
        if real in seen:
            raise UsageError(
                f"{seen[real]} {str(path)!r} would overwrite {what}; give it another name"
            )


def plot_suffixes() -> tuple[str, ...]:
    """The file suffixes matplotlib can write (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(f".{kind}" for kind in sorted(FigureCanvasBase.get_supported_filetypes()))


# becca worlds --------------------------------------------------------------------------------


def source_of(entry) -> str:
    """Where a registry entry comes from: its declared source, or the module defining its factory."""
    return (
        entry.source
        if entry.source != "worlds"
        else getattr(entry.factory, "__module__", entry.source)
    )


def cmd_worlds(args: argparse.Namespace) -> int:
    import worlds

    shown = sorted(
        (e.name + ("<name>" if e.name.endswith(":") else ""), source_of(e), e.description)
        for e in worlds.entries()
    )
    if not shown:
        print("no worlds registered")
        return 0
    width = max(len(name) for name, _, _ in shown)
    source_width = max(len(source) for _, source, _ in shown)
    for name, source, description in shown:
        print(f"{name:<{width}}  {source:<{source_width}}  {description}")
    for problem in worlds.load_problems():
        print(f"({problem})")
    return 0


# becca run -----------------------------------------------------------------------------------


def plot_rewards(rewards, path: Path, title: str) -> None:
    """Write a PNG of the reward's trailing moving average over a twentieth of the run (1 to 1000 steps)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from .report import moving_average

    window = int(np.clip(len(rewards) // 20, 1, 1000))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(np.arange(window, len(rewards) + 1), moving_average(rewards, window), lw=1.5)
    ax.set_xlabel("step")
    ax.set_ylabel(f"reward, moving average\nover {window} steps")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _resume(path: str, world, *, force: bool = False) -> Any:
    """The agent saved at ``path``, checked against ``world``: its sizes must match, and another
    world of the same sizes than the one it was trained in needs ``force`` (and is warned about)."""
    import becca

    p = Path(path)
    if not p.is_file():
        raise UsageError(f"--resume {path!r}: no such file")
    try:
        agent = becca.Agent.load(p)
    except (ValueError, OSError, KeyError, EOFError) as error:
        raise UsageError(f"--resume {path!r}: cannot load an agent from it ({error})") from None
    shape = (agent.n_observations, agent.n_actions)
    if shape != (world.n_observations, world.n_actions):
        raise UsageError(
            f"--resume {path!r}: the saved agent has {shape[0]} observations and {shape[1]} actions, "
            f"world {world.name!r} has {world.n_observations} and {world.n_actions}"
        )
    trained = (agent.trained_in or {}).get("name")
    if trained is not None and trained != world.name:
        if not force:
            raise UsageError(
                f"--resume {path!r}: the agent was trained in world {trained!r}, not {world.name!r} "
                "(same sizes); pass --force to resume it there"
            )
        print(
            f"becca: warning: --resume {path!r}: the agent was trained in world {trained!r}, "
            f"now runs in {world.name!r}",
            file=sys.stderr,
        )
    return agent


_STAT_NAMES = {"pairs": "model pairs"}


def _check_steps(steps: int, world) -> None:
    """``UsageError`` when the run's per-step record (reward, action, timings) would not fit in memory."""
    per_step = 8 * (3 + world.n_actions)
    try:
        memory = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        memory = 2**40
    if steps * per_step > memory:
        raise UsageError(
            f"--steps {steps}: the run's record would take {steps * per_step / 2**30:.0f} GiB, "
            f"more than this machine's {memory / 2**30:.0f} GiB of memory; "
            f"at most {memory // per_step} steps here"
        )


_RUN_STATE = (
    "run.observation",
    "run.reward",
)  # what the agent has not seen yet, saved with the world


def _restore_world(world, agent, path: str) -> tuple[Any, float] | None:
    """Restore ``world`` from the snapshot saved beside ``agent``; the (observation, reward) to go on from, or None."""
    saved = agent.world_state
    if not saved:
        print(
            f"becca: note: --resume {path!r} holds no world state: {world.name!r} restarts from reset(seed)",
            file=sys.stderr,
        )
        return None
    if not world.can_snapshot:
        print(
            f"becca: note: world {world.name!r} cannot snapshot its state: it restarts from reset(seed)",
            file=sys.stderr,
        )
        return None
    if any(key not in saved for key in _RUN_STATE):
        raise UsageError(f"--resume {path!r}: the saved world state lacks {', '.join(_RUN_STATE)}")
    try:
        world.restore({k: v for k, v in saved.items() if k not in _RUN_STATE})
    except ValueError as error:
        raise UsageError(f"--resume {path!r}: {error}") from None
    return saved["run.observation"], float(saved["run.reward"])


def cmd_run(args: argparse.Namespace) -> int:
    """``becca run``. SIGINT and SIGTERM end it at a step boundary; what it writes then covers
    the same completed steps (see :class:`becca.runner.StepBoundary`)."""
    from becca.runner import StepBoundary

    with StepBoundary() as boundary:
        status = _run(args)
    if boundary.received == "SIGTERM":
        return 128 + 15
    return EXIT_INTERRUPTED if boundary.received else status


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    import becca
    import worlds

    from .bench import AGENTS, agent_stats, make_pair, split_seed

    BECCA_KINDS = [
        kind for kind in AGENTS if kind.startswith("becca")
    ]  # the kinds that are a becca.Agent

    if args.steps < 1:
        raise UsageError(f"--steps must be a positive integer, got {args.steps}")
    if (args.save or args.resume) and args.agent not in BECCA_KINDS:
        raise UsageError(
            f"--save and --resume work with BECCA agents only (--agent {' or '.join(BECCA_KINDS)}), not with --agent {args.agent}"
        )
    options = parse_options(args.option)
    same_file = (
        args.save is not None
        and args.resume is not None
        and Path(args.save).resolve() == Path(args.resume).resolve()
    )
    save = _writable(args.save, "--save", force=args.force or same_file)
    plot = _writable(args.plot, "--plot", suffixes=plot_suffixes() if args.plot else ())
    record = _writable(
        args.record, "--record", suffixes=(".mcap",)
    )  # the recorder itself refuses to overwrite without --force
    _distinct(
        {"--save": save, "--plot": plot, "--record": record},
        {"--resume": None if same_file else args.resume},
    )

    start = None
    if args.seed is None:
        # Drawn here so that the log, the summary and the plot can name it: a run is reproduced with --seed.
        args.seed = int.from_bytes(os.urandom(4), "little") >> 1
        args.seed_drawn = True
    if args.resume:
        world = worlds.make(args.world, **options)
        world_seed, _ = split_seed(args.seed)
        try:
            agent = _resume(args.resume, world, force=args.force)
            start = _restore_world(world, agent, args.resume)
        except BaseException:
            world.close()
            raise
    else:
        world, agent, world_seed = make_pair(args.world, args.agent, args.seed, options=options)
    try:
        _check_steps(args.steps, world)
        callbacks = []
        if record is not None:
            from testbed.logs import Recorder

            # The recorder logs the world's seed and options itself; add what only the command line knows.
            metadata = {
                "agent": args.agent,
                "run_seed": args.seed,
                "run_seed_drawn": getattr(args, "seed_drawn", False),
                "resumed_from": args.resume,
            }
            callbacks.append(Recorder(record, force=args.force, metadata=metadata))
        result = becca.run(
            agent,
            world,
            args.steps,
            seed=world_seed,
            progress=not args.quiet,
            callbacks=callbacks,
            start=start,
        )
        world_state = None
        if save is not None and world.can_snapshot and result.observation is not None:
            world_state = {
                **world.snapshot(),
                "run.observation": result.observation,
                "run.reward": np.array(result.reward),
            }
    finally:
        world.close()

    stats = agent_stats(agent)
    drawn = getattr(args, "seed_drawn", False)
    # The work first, so that nothing is lost when stdout goes away while printing.
    if plot is not None and result.steps:
        plot_rewards(result.rewards, plot, f"{args.world}, {args.agent}, seed {args.seed}")
    saved = save is not None and not result.torn  # a run stopped inside a step saves nothing
    if saved:
        agent.save(save, world_state=world_state)
    if args.json:
        summary = {
            "world": args.world,
            "agent": args.agent,
            "seed": args.seed,
            "seed_drawn": drawn,
            "steps": result.steps,
            "steps_requested": result.steps_requested,
            "interrupted": result.interrupted,
            "mean_reward": result.mean_reward if result.steps else None,
            "last_half_mean": result.last_half_mean if result.steps else None,
            "ms_per_step": result.ms_per_step if result.steps else None,
            "agent_stats": stats,
            "episodes": result.extra.get("episodes"),
            "plot": None if plot is None or not result.steps else str(plot),
            "recording": None if record is None else str(record),
            "saved_agent": str(save) if saved else None,
            "world_state_saved": bool(saved and world_state),
        }
        print(json.dumps(summary))
        return EXIT_INTERRUPTED if result.interrupted else 0
    done = (
        f"{result.steps}"
        if not result.interrupted
        else f"{result.steps} of {result.steps_requested} (interrupted"
        + (f" by {result.stopped_by}" if result.stopped_by else "")
        + ")"
    )
    seed_note = f" (drawn; --seed {args.seed} repeats this run)" if drawn else ""
    print(f"{args.world}: agent {args.agent}, seed {args.seed}{seed_note}")
    print(f"  steps           {done}")
    print(f"  mean reward     {result.mean_reward:+.4f}")
    print(f"  last-half mean  {result.last_half_mean:+.4f}")
    if result.steps:
        agent_ms = float(result.agent_seconds.mean() * 1e3)
        world_ms = float(result.world_seconds.mean() * 1e3)
        print(
            f"  ms/step         {result.ms_per_step:.3f} median (mean: agent {agent_ms:.3f}, world {world_ms:.3f})"
        )
    if stats:
        print(
            "  agent           "
            + ", ".join(f"{v} {_STAT_NAMES.get(k, k.replace('_', ' '))}" for k, v in stats.items())
        )
    if "episodes" in result.extra:
        print(f"  episodes        {result.extra['episodes']}")
    if plot is not None and result.steps:
        print(f"  plot            {plot}")
    if record is not None:
        print(f"  recording       {record}")
    if save is not None and result.torn:
        print(f"  saved agent     not saved: stopped inside a step ({save} keeps what it had)")
        return EXIT_INTERRUPTED
    if save is not None:
        print(f"  saved agent     {save}")
        print(
            "  world state     saved with it: --resume continues exactly"
            if world_state
            else f"  world state     not saved: world {args.world!r} restarts on --resume"
        )
    return EXIT_INTERRUPTED if result.interrupted else 0


@contextlib.contextmanager
def sigterm_as_ctrl_c():
    """SIGTERM raises ``KeyboardInterrupt`` inside: a benchmark or sweep ends as on Ctrl-C
    (finished cells kept, running ones stopped) instead of dying with its table half written."""

    def interrupt(number, frame):
        raise KeyboardInterrupt

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


# becca bench ---------------------------------------------------------------------------------


def cmd_bench(args: argparse.Namespace) -> int:
    from . import bench

    if args.seeds < 1:
        raise UsageError(f"--seeds must be a positive integer, got {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.steps < 2:
        raise UsageError(f"--steps must be at least 2, got {args.steps}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {args.out!r} is a file, expected a directory")
    with sigterm_as_ctrl_c():
        results = bench.run_bench(
            args.worlds,
            args.agents,
            range(args.seeds),
            args.steps,
            jobs=args.jobs,
            progress=not args.quiet,
        )
    print(bench.table_markdown(results["cells"]))
    paths = bench.write_outputs(results, out)
    print(
        f"\nresults: {paths['json']}\ntable:   {paths['table']}\nplot:    {paths['plot']}",
        file=sys.stderr,
    )
    if args.doc:
        from testbed import benchdoc

        bench.write_doc(results)
        print(
            f"doc:     {benchdoc.DOC} (section 'classic'), {bench.DOC_FIGURE}",
            file=sys.stderr,
        )
    if results["meta"]["interrupted"]:
        return EXIT_INTERRUPTED
    return 1 if any(c.get("error") for c in results["cells"]) else 0


# becca sweep ---------------------------------------------------------------------------------


def cmd_sweep(args: argparse.Namespace) -> int:
    import importlib.util

    from . import sweep

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address goes with --backend ray")
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise UsageError(
            "--backend ray needs Ray, which is not installed: .venv/bin/pip install -e '.[ray]'"
        )
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out!r} is a file, expected a directory")
    spec = sweep.load(args.file)  # a SweepFileError (ValueError) names the file and key: exit 2
    with sigterm_as_ctrl_c():
        result = sweep.run(
            spec,
            args.out,
            backend=args.backend,
            address=args.address,
            jobs=args.jobs,
            progress=not args.quiet,
        )
    print(sweep.summary_markdown(result.rows))
    done = f"{len(spec)} cells: {result.ran} run, {result.skipped} already done, {result.failed} failed"
    if result.interrupted:
        done += f", {len(spec) - result.skipped - result.ran} not run (interrupted: rerun to go on)"
    print(f"\n{done}\ntable: {result.table}\nplot:  {result.plot}", file=sys.stderr)
    if result.interrupted:
        return EXIT_INTERRUPTED
    return 1 if result.failed else 0


# becca new-world / check-world ---------------------------------------------------------------


def cmd_new_world(args: argparse.Namespace) -> int:
    from .scaffold import new_world

    written = new_world(args.name, template=args.template, directory=args.dir, force=args.force)
    print("\n".join(f"wrote {path}" for path in written))
    found = (
        ""
        if Path(args.dir).resolve() == Path("becca_worlds").resolve()
        else f"BECCA_WORLDS_DIR={args.dir} "
    )
    print(
        f"next: {found}becca check-world {args.name}; pytest {written[-1]}; {found}becca run {args.name}"
    )
    return 0


def cmd_check_world(args: argparse.Namespace) -> int:
    import worlds

    bar = {} if args.bar is None else {"bar_ms": args.bar}
    report = worlds.check(
        args.world, options=parse_options(args.option), steps=args.steps, seed=args.seed, **bar
    )
    if args.json:
        print(
            json.dumps(
                {
                    "world": report.world,
                    "ok": report.ok,
                    "steps": report.steps,
                    "seed": report.seed,
                    "problems": [{"check": p.check, "message": p.message} for p in report.problems],
                    "notes": report.notes,
                    "measured": report.measured,
                }
            )
        )
    else:
        print(report.format())
    return 0 if report.ok else 1


# becca replay / report -----------------------------------------------------------------------


def _log(path: str) -> Path:
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"log {path!r}: no such file")
    return p


def cmd_replay(args: argparse.Namespace) -> int:
    log = _log(args.log)
    video = _writable(args.video, "--video", suffixes=(".mp4",))
    from .replay import replay_video

    frames = replay_video(log, video)
    print(f"video: {video} ({frames} frames)")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    log = _log(args.log)
    out = _writable(args.out or str(log.with_suffix(".png")), "--out", suffixes=plot_suffixes())
    _distinct({"--out": out}, {"the log": str(log)})
    from .report import write_report

    write_report(log, out)
    print(f"report: {out}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    import warnings

    from .export import export_minari

    with warnings.catch_warnings():
        # Minari warns that the dataset names no Gymnasium env (a log has none to name).
        warnings.filterwarnings("ignore", category=UserWarning, module="minari")
        summary = export_minari(args.logs, args.minari)
    print(
        f"minari: {summary['dataset_id']} in {summary['path']} "
        f"({summary['logs']} logs, {summary['episodes']} episodes, {summary['steps']} steps)"
    )
    return 0


# the parser ----------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    from .bench import AGENTS, CLASSIC_WORLDS, DEFAULT_AGENTS

    parser = _Parser(
        prog="becca",
        description="BECCA and its testbed: run agents in worlds, benchmark, replay and report.",
    )
    parser.add_argument("--version", action="version", version=f"becca {_version()}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    p = commands.add_parser(
        "worlds", help="list the worlds with descriptions and where they come from"
    )
    p.set_defaults(func=cmd_worlds)

    p = commands.add_parser("run", help="run one agent in one world")
    p.add_argument("world", help="world name (see 'becca worlds')")
    p.add_argument("--steps", type=int, default=1000, help="steps to run (default 1000)")
    p.add_argument(
        "--seed",
        type=seed_value,
        default=None,
        help="seed of the world and the agent (default: one drawn at random, printed and recorded)",
    )
    p.add_argument("--agent", choices=AGENTS, default="becca", help="agent kind (default becca)")
    p.add_argument("--plot", metavar="PNG", help="write the reward's moving average to this PNG")
    p.add_argument(
        "--save", metavar="NPZ", help="save the agent here at the end (BECCA agents only)"
    )
    p.add_argument(
        "--resume", metavar="NPZ", help="start from an agent saved with --save (BECCA agents only)"
    )
    p.add_argument("--record", metavar="MCAP", help="record the run to this MCAP file")
    p.add_argument(
        "--force", action="store_true", help="overwrite existing --record and --save files"
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="world option; repeatable; values are int, float, true/false, JSON or text",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object (for scripts)"
    )
    p.set_defaults(func=cmd_run)

    p = commands.add_parser(
        "bench", help="run worlds x agents x seeds in parallel and tabulate the scores"
    )
    p.add_argument(
        "--worlds",
        nargs="+",
        default=list(CLASSIC_WORLDS),
        metavar="WORLD",
        help="default: the classic worlds",
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=list(DEFAULT_AGENTS),
        choices=AGENTS,
        metavar="AGENT",
        help=f"any of {' '.join(AGENTS)}; default: {' '.join(DEFAULT_AGENTS)}",
    )
    p.add_argument("--seeds", type=int, default=5, help="number of seeds, 0..N-1 (default 5)")
    p.add_argument("--steps", type=int, default=20_000, help="steps per run (default 20000)")
    p.add_argument(
        "--jobs", type=int, default=None, help="parallel processes (default: one per core)"
    )
    p.add_argument(
        "--out",
        default="out/bench",
        metavar="DIR",
        help="where results.json, table.md and curves.png go (default out/bench)",
    )
    p.add_argument(
        "--doc",
        action="store_true",
        help="also write the table into docs/benchmarks.md (section 'classic') and the plot into docs/figures/bench_classic.png",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_bench)

    p = commands.add_parser(
        "sweep", help="run a sweep file: worlds x options x agents x config x seeds; resumable"
    )
    p.add_argument("file", help="the sweep's TOML file (see examples/sweeps/ and testbed/sweep/)")
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool here (default); ray: Ray tasks",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="Ray cluster to join, e.g. 'auto' or HOST:6379 (default: RAY_ADDRESS, else start Ray here)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="parallel processes here, or CPUs of a Ray started here (default: one per core)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="where results.csv, summary.png and logs/ go (default: the file's 'out', else out/sweeps/NAME)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    from .scaffold import TEMPLATES

    p = commands.add_parser(
        "new-world", help="write a new world (module, MJCF scene, test) that runs out of the box"
    )
    p.add_argument("name", help="the world's name: lower-case letters, digits and _")
    p.add_argument(
        "--from",
        dest="template",
        choices=TEMPLATES,
        default="blank",
        help="what to start from (default blank: a slider on a rail)",
    )
    p.add_argument(
        "--dir",
        default="becca_worlds",
        metavar="DIR",
        help="where to write it (default ./becca_worlds, where the registry looks)",
    )
    p.add_argument("--force", action="store_true", help="overwrite the world's files if they exist")
    p.set_defaults(func=cmd_new_world)

    p = commands.add_parser(
        "check-world",
        help="check a world's shapes, ranges, determinism, reset, state, rendering, expert and step cost",
    )
    p.add_argument("world", help="world name (see 'becca worlds')")
    p.add_argument(
        "--steps", type=int, default=300, help="random steps per run, at least 20 (default 300)"
    )
    p.add_argument(
        "--seed",
        type=seed_value,
        default=0,
        help="seed of the resets and random actions (default 0)",
    )
    p.add_argument(
        "--bar",
        type=float,
        default=None,
        metavar="MS",
        help="step-cost bar, ms median wall-clock (default 1, worlds.world_checker.SPEED_BAR_MS)",
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="world option; repeatable",
    )
    p.add_argument(
        "--json", action="store_true", help="print the report as one JSON object (for scripts)"
    )
    p.set_defaults(func=cmd_check_world)

    p = commands.add_parser("replay", help="render a recorded run to a video")
    p.add_argument("log", help="MCAP file written by 'becca run --record'")
    p.add_argument("--video", required=True, metavar="MP4", help="the video to write (overwritten)")
    p.set_defaults(func=cmd_replay)

    p = commands.add_parser("report", help="plot a recorded run")
    p.add_argument("log", help="MCAP file written by 'becca run --record'")
    p.add_argument(
        "--out",
        metavar="PNG",
        help="the PNG to write, overwritten (default: the log's name with .png)",
    )
    p.set_defaults(func=cmd_report)

    p = commands.add_parser("export", help="write recorded runs as an offline-RL dataset (Minari)")
    p.add_argument(
        "logs", help="an MCAP log written by 'becca run --record', or a directory of them"
    )
    p.add_argument(
        "--minari",
        required=True,
        metavar="NAME",
        help="the Minari dataset id to write, e.g. becca/mural-v0 (under MINARI_DATASETS_PATH)",
    )
    p.set_defaults(func=cmd_export)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    stdout = sys.stdout = _PipeSafeStdout(sys.stdout)
    try:
        return _main(argv)
    finally:
        sys.stdout = stdout.stream


def _main(argv: Sequence[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except UsageError as error:
        print(f"becca: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, OSError) as error:
        # Bad input the libraries caught (unknown world or option, a file that is not what it should be).
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"becca: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("becca: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
