"""Benchmark of recorded logs (testbed.logs): recording overhead, file size, read/replay/report speed.

Recording overhead: BECCA in the MuJoCo mural (64x64 camera, 5x5 view) is run
with ``becca.run`` without and with a ``Recorder`` callback, alternating, ``--repeats`` times
each, every run with a fresh world and agent and the same seeds, so each does the
same work; wall-clock and process CPU time are taken per run, and the recorder's
own work as the main thread's CPU time inside its hooks (steady on a shared
machine, where whole-run times carry the load of other processes).

Then 10,000-step logs of other worlds give file sizes, and the mural log is read,
replayed and reported. Writes section "logs" of docs/benchmarks.md and, from the
recorded mural run, docs/figures/report_example.png.

    .venv/bin/python scripts/bench_logs.py            # about 6 minutes on 2 cores
    .venv/bin/python scripts/bench_logs.py --steps 2000 --repeats 1 --no-doc
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import becca
import worlds
from testbed import logs
from testbed.benchdoc import update_section
from testbed.logs.recorder import MAX_CHUNK_BYTES, STEPS_PER_CHUNK
from testbed.replay import replay_video
from testbed.report import write_report

REPO = Path(__file__).resolve().parents[1]
FIGURE = REPO / "docs" / "figures" / "report_example.png"
AGENT_SEED, WORLD_SEED = 0, 0


class TimedRecorder(logs.Recorder):
    """A Recorder that adds up the CPU seconds of the calling thread spent in its own hooks.

    Thread CPU time leaves out other processes holding the cores and MuJoCo's render
    threads, so it is the recorder's own work, steady on a shared machine.
    """

    seconds = 0.0

    def on_start(self, *args) -> None:
        t = time.thread_time()
        super().on_start(*args)
        self.seconds += time.thread_time() - t

    def on_step(self, *args) -> None:
        t = time.thread_time()
        super().on_step(*args)
        self.seconds += time.thread_time() - t

    def on_end(self, *args) -> None:
        t = time.thread_time()
        super().on_end(*args)
        self.seconds += time.thread_time() - t


def timed_run(
    world_name: str, steps: int, path: Path | None, **record_options
) -> tuple[float, float, float, int]:
    """(wall seconds, CPU seconds of this process, recorder CPU seconds, file bytes) of one fresh ``becca.run``."""
    with worlds.make(world_name) as world:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=AGENT_SEED)
        callbacks = [TimedRecorder(path, force=True, **record_options)] if path is not None else []
        t, c = time.perf_counter(), time.process_time()
        becca.run(agent, world, steps, seed=WORLD_SEED, callbacks=callbacks)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
    recorder = callbacks[0].seconds if callbacks else 0.0
    return wall, cpu, recorder, path.stat().st_size if path is not None else 0


def clock(function, *args, **kwargs) -> tuple[float, object]:
    t = time.perf_counter()
    value = function(*args, **kwargs)
    return time.perf_counter() - t, value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=10_000, help="steps per run (default 10000)")
    parser.add_argument(
        "--repeats", type=int, default=5, help="runs per condition, alternating (default 5)"
    )
    parser.add_argument(
        "--no-doc",
        action="store_true",
        help="print the section instead of writing docs/benchmarks.md and the figure",
    )
    args = parser.parse_args(argv)
    if args.steps < 100 or args.repeats < 1:
        parser.error("need --steps >= 100 and --repeats >= 1")
    n = args.steps

    with tempfile.TemporaryDirectory(prefix="bench-logs-") as tmp:
        tmp = Path(tmp)
        mural_log = tmp / "mural.mcap"
        timed_run("mural", 50, None)  # warm up: OpenGL backend probe, imports, caches
        timed_run("mural", 50, tmp / "warm-up.mcap")

        plain, recorded, plain_cpu, recorded_cpu, inside = [], [], [], [], []
        for repeat in range(args.repeats):
            wall, cpu, _, _ = timed_run("mural", n, None)
            plain.append(wall)
            plain_cpu.append(cpu)
            wall, cpu, seconds, mural_size = timed_run("mural", n, mural_log)
            recorded.append(wall)
            recorded_cpu.append(cpu)
            inside.append(seconds)
            print(
                f"separate {repeat + 1}: plain {plain[-1]:.2f} s (CPU {plain_cpu[-1]:.2f}), recorded {wall:.2f} s (CPU {cpu:.2f}, recorder {seconds:.2f})",
                file=sys.stderr,
            )

        sizes = [("mural", "64x64 camera + 5x5 view", mural_size)]
        for name, label, options in (
            ("mural", "5x5 view only (camera=False)", {"camera": False}),
            ("image_1D", "100x200 numpy picture, no view", {}),
            ("grid_1D", "small numpy picture", {}),
            ("fruit", "none", {}),
        ):
            _, _, _, size = timed_run(name, n, tmp / f"{name}-{len(sizes)}.mcap", **options)
            sizes.append((name, label, size))
            print(f"size {name} ({label}): {size / 1e6:.2f} MB", file=sys.stderr)

        read_plain, _ = clock(logs.read, mural_log)
        read_images, _ = clock(logs.read, mural_log, images=True)
        iter_seconds, count = clock(lambda: sum(1 for _ in logs.iter_steps(mural_log)))
        replay_seconds, frames = clock(
            replay_video, mural_log, tmp / "replay.mp4", stop=min(2000, n)
        )
        report_seconds, _ = clock(write_report, mural_log, tmp / "report.png")
        if not args.no_doc:
            FIGURE.parent.mkdir(parents=True, exist_ok=True)
            write_report(mural_log, FIGURE)

    best_plain, best_recorded = min(plain), min(recorded)
    med_plain, med_recorded = statistics.median(plain), statistics.median(recorded)
    cpu_plain, cpu_recorded = min(plain_cpu), min(recorded_cpu)
    own = statistics.median(inside)
    ms = lambda seconds: f"{1e3 * seconds / n:.3f}"  # noqa: E731
    pct = lambda a, b: f"{100 * (a / b - 1):+.1f}%"  # noqa: E731
    lines = [
        "## Recorded logs (testbed.logs, MCAP)",
        "",
        f"`scripts/bench_logs.py`: BECCA (default `Config`, agent seed {AGENT_SEED}) on the MuJoCo `mural` (64x64 camera "
        f"frames, 5x5 view, world seed {WORLD_SEED}), {n:,} steps per run: `becca.run` without and with a `Recorder` callback, "
        f"alternating, {args.repeats} of each, every run with a fresh world and agent doing the same work.",
        "",
        f"| mural, {n:,} steps | not recorded, ms/step | recorded, ms/step | overhead |",
        "|---|---:|---:|---:|",
        f"| wall clock, best of {args.repeats} | {ms(best_plain)} | {ms(best_recorded)} | {pct(best_recorded, best_plain)} |",
        f"| wall clock, median of {args.repeats} | {ms(med_plain)} | {ms(med_recorded)} | {pct(med_recorded, med_plain)} |",
        f"| process CPU (all threads), best of {args.repeats} | {ms(cpu_plain)} | {ms(cpu_recorded)} | {pct(cpu_recorded, cpu_plain)} |",
        "",
        f"The recorder's own work (CPU time of the main thread inside its hooks, median of the recorded runs) is "
        f"**{ms(own)} ms/step, {100 * own / best_plain:.1f}% of the best unrecorded wall time** and "
        f"{100 * own / cpu_plain:.1f}% of the best unrecorded CPU time; the budget is 25%. Whole runs on this shared "
        "2-core machine vary by tens of percent with the load of other processes (the world's software rendering "
        "most), and the rows above carry that noise; the recorder's own time does not.",
        "",
        f"File size per 10,000 steps, from {n:,}-step runs of BECCA (every topic every step; zstd-compressed chunks; "
        "the final agent snapshot included):",
        "",
        "| world | images recorded | MB per 10,000 steps | bytes/step |",
        "|---|---|---:|---:|",
    ]
    for name, label, size in sizes:
        lines.append(f"| {name} | {label} | {size / n * 1e4 / 1e6:.2f} | {size / n:,.0f} |")
    lines += [
        "",
        f"Reading the {n:,}-step mural log ({mural_size / 1e6:.1f} MB): `logs.read` {read_plain:.2f} s, "
        f"with images {read_images:.2f} s, `logs.iter_steps` {iter_seconds:.2f} s ({count:,} steps); "
        f"`replay_video` of {frames:,} frames {replay_seconds:.2f} s ({1e3 * replay_seconds / frames:.2f} ms/frame); "
        f"`write_report` {report_seconds:.2f} s.",
        "",
        f"Crash safety: a chunk is closed every {STEPS_PER_CHUNK} steps (or at {MAX_CHUNK_BYTES >> 20} MiB), so a run killed "
        f"with SIGKILL loses at most its last {STEPS_PER_CHUNK} steps. docs/figures/report_example.png is `write_report` "
        "of the last recorded mural run above.",
    ]
    markdown = "\n".join(lines)
    print(markdown)
    if not args.no_doc:
        update_section("logs", markdown)
        print(f"\nwrote section 'logs' of docs/benchmarks.md and {FIGURE}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
