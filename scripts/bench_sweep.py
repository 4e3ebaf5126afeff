"""How the time of a 100-cell sweep scales with workers, written to docs/benchmarks.md section "sweeps".

Runs ``examples/sweeps/exploration.toml`` (BECCA's exploration rate on grid_1D, 8 values
x 10 seeds, plus the random and expert runs of each seed: 100 cells) from scratch on the
local process pool with 1 and 2 workers (``--jobs``), and on a local Ray with 2 CPUs
(unless ``--no-ray`` or Ray is not installed), each into a fresh temporary directory.
It checks that every backend gives the same table, and writes the timings, the sweep's
scores and its summary plot (``docs/figures/sweep_exploration.png``), and how to run a
sweep on a Ray cluster::

    python scripts/bench_sweep.py                   # 1 and 2 workers, and Ray
    python scripts/bench_sweep.py --jobs 1 2 4      # more workers (on a bigger machine)
    python scripts/bench_sweep.py --no-doc          # print only
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from testbed import (
    benchdoc,
    sweep,  # noqa: E402
)

REPO = Path(__file__).resolve().parents[1]
SWEEP_FILE = REPO / "examples" / "sweeps" / "exploration.toml"
FIGURE = REPO / "docs" / "figures" / "sweep_exploration.png"


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def time_sweep(spec: sweep.Sweep, backend: str, jobs: int) -> dict:
    """Run ``spec`` from scratch on ``backend`` with ``jobs`` workers; wall-clock and CPU seconds, and the rows."""
    out = Path(tempfile.mkdtemp(prefix=f"bench_sweep_{backend}{jobs}_"))
    startup = 0.0
    try:
        if backend == "ray":
            import ray

            t0 = time.perf_counter()
            ray.init(
                num_cpus=jobs,
                include_dashboard=False,
                runtime_env={
                    "env_vars": {
                        "OMP_NUM_THREADS": "1",
                        "OPENBLAS_NUM_THREADS": "1",
                        "MKL_NUM_THREADS": "1",
                    }
                },
            )
            startup = time.perf_counter() - t0
        load_before = _load()
        t0 = time.perf_counter()
        result = sweep.run(spec, out, backend=backend, jobs=jobs)
        wall = time.perf_counter() - t0
        if backend == "ray":
            ray.shutdown()
        if result.failed or result.interrupted or result.ran != len(spec):
            raise RuntimeError(
                f"{backend} with {jobs} workers: {result.ran} of {len(spec)} cells ran, {result.failed} failed"
            )
        return {
            "backend": backend, "jobs": jobs, "wall": wall, "startup": startup, "rows": result.rows,
            "cell_wall": sum(r["wall_seconds"] for r in result.rows), "cell_cpu": sum(r["cpu_seconds"] for r in result.rows),
            "load": (load_before, _load()),
        }  # fmt: skip
    finally:
        shutil.rmtree(out, ignore_errors=True)


def reproducible(rows: list[dict]) -> list[dict]:
    drop = (*sweep.TIMING_COLUMNS, "revision", "log")
    return [{k: v for k, v in row.items() if k not in drop} for row in rows]


HOW_TO = """### Running a sweep on a Ray cluster

1. Every node needs the same code and environment: this repository (same revision) with
   `scripts/setup.sh` (its dev extra includes Ray) or `pip install -e '.[ray]'`, the same
   Python and Ray versions, and for MuJoCo worlds the EGL/OSMesa libraries (setup.sh
   installs them). A task imports `testbed.sweep` and runs `testbed.cell.run_cell`,
   so the package must be importable on every worker.
2. Start the head, then join each other node to it:

   ```sh
   ray start --head --port=6379            # on the head node
   ray start --address=HEAD_IP:6379        # on every other node
   ray status                              # CPUs the cluster offers
   ```

3. Run the sweep from the head node (or any node of the cluster):

   ```sh
   becca sweep examples/sweeps/exploration.toml --backend ray --address auto      # on the head
   becca sweep FILE --backend ray --address HEAD_IP:6379 --out /shared/sweeps/x    # from another node
   ```

   Without `--address`, `RAY_ADDRESS` is used when set, else a Ray is started on this
   machine with `--jobs` CPUs. Each cell is one Ray task of one CPU.
   A cluster with token authentication (Ray 2.52 and later, `RAY_AUTH_MODE=token`;
   Ray has said it will become the default) needs the same token on every node and in
   the driver: generate it once with `ray get-auth-token --generate` and give it to each
   as `RAY_AUTH_TOKEN` (see Ray's "Ray token authentication" guide). Without it, joining
   fails and `becca sweep` exits with "Failed to connect to Ray cluster".
4. The driver (the `becca sweep` process) alone writes `results.csv`, `summary.png` and
   `sweep.json`. With `record = true` each task writes its MCAP log on the node it runs
   on, at `OUT/logs/...`: give `--out` a directory on storage shared by every node
   (NFS or similar) and mounted at the same path everywhere, or the logs stay scattered
   over the nodes' local disks.
5. Ctrl-C in the driver cancels the tasks still running; the finished cells are in the
   table. Running the same command again runs only the cells not yet done, on either
   backend: the table does not depend on where a cell ran."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--jobs",
        type=int,
        nargs="+",
        default=[1, 2],
        help="local worker counts to time (default 1 2)",
    )
    parser.add_argument("--ray-jobs", type=int, default=2, help="CPUs of the local Ray (default 2)")
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray backend")
    parser.add_argument(
        "--no-doc", action="store_true", help="print the section without writing docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    if any(j < 1 for j in args.jobs) or args.ray_jobs < 1:
        parser.error("worker counts must be positive integers")

    spec = sweep.load(SWEEP_FILE)
    runs = []
    plan = [("local", j) for j in args.jobs]
    if not args.no_ray:
        if importlib.util.find_spec("ray") is None:
            print("bench_sweep: Ray is not installed; skipping the ray backend", file=sys.stderr)
        else:
            plan.append(("ray", args.ray_jobs))
    for backend, jobs in plan:
        run = time_sweep(spec, backend, jobs)
        runs.append(run)
        print(
            f"{backend:5s} {jobs} workers: {run['wall']:7.1f} s wall (+{run['startup']:.1f} s startup), load {run['load'][0]:.1f} -> {run['load'][1]:.1f}",
            flush=True,
        )
    for run in runs[1:]:
        differ = [
            a["key"]
            for a, b in zip(reproducible(run["rows"]), reproducible(runs[0]["rows"]))
            if a != b
        ]
        if differ or len(run["rows"]) != len(runs[0]["rows"]):
            raise SystemExit(
                f"bench_sweep: {run['backend']} with {run['jobs']} workers gave a different table ({len(differ)} rows differ, e.g. cell {differ[:1]}) "
                f"from local with {runs[0]['jobs']}: did the code change while the benchmark ran?"
            )

    base = next((r for r in runs if r["backend"] == "local" and r["jobs"] == 1), runs[0])
    steps = sorted({r["steps"] for r in base["rows"]})
    lines = [
        "## Sweeps",
        "",
        f"`becca sweep` (testbed/sweep/) on `examples/sweeps/exploration.toml`: BECCA's exploration rate on grid_1D, "
        f"8 values x 10 seeds, plus the random and expert runs of each seed: {len(spec)} cells of {', '.join(map(str, steps))} steps, "
        f"run from scratch with each backend. Every backend gave the same table (all columns but timings). "
        f"Produced by `scripts/bench_sweep.py`.",
        "",
        "| backend | workers | wall-clock s | cells per minute | speedup vs 1 local worker | cells' CPU s | cells' wall-clock s | cores used | 1-min load before → after |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for run in runs:
        wall = f"{run['wall']:.1f}" + (
            f" (+{run['startup']:.1f} to start Ray)" if run["backend"] == "ray" else ""
        )
        lines.append(
            f"| {run['backend']} | {run['jobs']} | {wall} | {60 * len(spec) / run['wall']:.0f} | {base['wall'] / run['wall']:.2f} | "
            f"{run['cell_cpu']:.1f} | {run['cell_wall']:.1f} | {run['cell_cpu'] / run['wall']:.2f} | {run['load'][0]:.1f} → {run['load'][1]:.1f} |"
        )
    lines += [
        "",
        f"- The machine has {os.cpu_count()} cores, shared with other work: a 1-minute load average above the cores means "
        "workers waited for a core, and the wall-clock times (and the speedup) are then worse than on a quiet machine.",
        "- *wall-clock s*: the whole `sweep.run`, pool or Ray tasks included; for Ray, starting a local Ray (`ray.init`) is "
        "timed apart. *Cells' CPU s* and *cells' wall-clock s*: the CPU and wall-clock time of each cell (world and agent "
        "built and run, in its worker), added up over the cells; *cores used*: cells' CPU s / wall-clock s, the cores the "
        "sweep actually got. Cells' wall-clock above their CPU means the workers waited for a core.",
        "- Each worker process starts by importing numpy, MuJoCo and the worlds (about a second), so for cells this short "
        "the pool's start-up is part of the cost; the speedup approaches the number of workers as cells get longer.",
        "",
        "Scores of the sweep (from the first run):",
        "",
        sweep.summary_markdown(base["rows"]),
        "",
        f"![normalized score against the exploration rate]({os.path.relpath(FIGURE, benchdoc.DOC.parent)})",
        "",
        HOW_TO,
    ]
    markdown = "\n".join(lines)
    if args.no_doc:
        print(markdown)
        return 0
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    sweep.plot_summary(base["rows"], FIGURE, title="exploration on grid_1D")
    benchdoc.update_section("sweeps", markdown)
    print(f"wrote section 'sweeps' of {benchdoc.DOC} and {FIGURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
