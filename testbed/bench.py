"""The benchmark suite: worlds x agents x seeds, run in parallel, scored and reported.

One *cell* is one agent kind learning in one world from one seed for a fixed number of
steps. :func:`run_cell` (:mod:`testbed.cell`) runs a cell in whatever process calls it
and returns a :class:`CellResult`; :func:`run_cells` (:mod:`testbed.pool`) runs many
cells over the machine's cores; :func:`run_bench` builds the grid of cells and returns
their JSON-ready dicts; :func:`summarize`, :func:`table_markdown`
and :func:`plot_curves` turn cells into rows, a markdown table and a figure;
:func:`write_outputs` writes all three to a directory and :func:`write_doc` into
``docs/benchmarks.md``. Later sweeps reuse the same functions.

The score of a run is its mean reward per step over the second half of the run
(``last_half_mean``). The normalized score of a run is
``(agent - random) / (expert - random)``: 0 is chance, 1 is the hand-written expert.
It is taken against the random and expert runs of the same world and seed when
they exist, else against the mean of those runs over seeds.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import sys
import time
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from becca.baselines import KINDS as AGENTS

from . import benchdoc
from .benchdoc import revision  # noqa: F401  (the benchmark's API: bench.revision())
from .cell import (  # noqa: F401  (the benchmark's API: one cell, run and scored)
    CURVE_POINTS,
    CellResult,
    agent_stats,
    learning_curve,
    make_pair,
    run_cell,
    split_seed,
)
from .pool import run_cells

# The agents a benchmark runs unless told otherwise (AGENTS lists every kind there is).
DEFAULT_AGENTS = ("becca", "random", "qlearning", "expert")

CLASSIC_WORLDS = (
    "grid_1D",
    "grid_1D_ms",
    "grid_1D_noise",
    "grid_1D_delay",
    "grid_2D",
    "grid_2D_dc",
    "fruit",
    "image_1D",
)

# Mean reward per step that BECCA 0.6.2 reported on its own versions of these worlds
# (its benchmark, brohrer/becca; docs/paper.md, "Sources"): trained 1e4 steps, then tested 1e4.
PUBLISHED_0_6_2 = {
    "grid_1D": 0.890,
    "grid_1D_delay": 0.642,
    "grid_1D_ms": 0.776,
    "grid_1D_noise": 0.650,
    "grid_2D": 0.765,
    "grid_2D_dc": 0.714,
    "image_1D": 0.889,
    "image_2D": 0.744,
    "fruit": 0.998,
}

# Beside the benchmarks page: the checkout's docs/, or ./docs for an installed package.
DOC_FIGURE = benchdoc.DOC.parent / "figures" / "bench_classic.png"


def run_bench(
    worlds: Sequence[str] = CLASSIC_WORLDS,
    agents: Sequence[str] = DEFAULT_AGENTS,
    seeds: Sequence[int] = range(5),
    steps: int = 20_000,
    *,
    jobs: int | None = None,
    progress: bool = False,
    options: dict[str, dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """Run every world x agent x seed for ``steps`` steps; return ``{"meta": ..., "cells": [...]}``.

    ``options`` maps a world name to the options it is made with. The adapter worlds
    (``dmc:*``, ``gym:*``) have no expert, so the expert is not run on them.
    Unknown world names or agent kinds raise ``ValueError`` before anything runs.
    """
    import worlds as registry

    worlds, agents, seeds = list(worlds), list(agents), [int(s) for s in seeds]
    known = registry.available()
    unknown = [w for w in worlds if w not in known and ":" not in w]
    if unknown:
        raise ValueError(f"unknown world {unknown[0]!r}; available worlds: {', '.join(known)}")
    bad = [a for a in agents if a not in AGENTS]
    if bad:
        raise ValueError(f"unknown agent {bad[0]!r}; expected one of {', '.join(AGENTS)}")
    if not isinstance(steps, (int, np.integer)) or steps < 2:
        raise ValueError(f"steps must be an integer >= 2, got {steps!r}")
    if not worlds or not agents or not seeds:
        raise ValueError("need at least one world, one agent and one seed")
    options = options or {}
    specs = [
        {"world": w, "agent": a, "seed": s, "steps": int(steps), "options": options.get(w, {})}
        for w in worlds
        for a in agents
        if not (a == "expert" and ":" in w)
        for s in seeds
    ]
    started = time.perf_counter()
    results, interrupted = run_cells(specs, jobs=jobs, progress=progress)
    cells = [cell.as_dict() for cell in results]
    meta = {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "worlds": worlds,
        "options": {w: options[w] for w in worlds if w in options},
        "agents": agents,
        "seeds": seeds,
        "steps": int(steps),
        "jobs": int(jobs or os.cpu_count() or 1),
        "wall_seconds": time.perf_counter() - started,
        "interrupted": interrupted,
        "command": " ".join(["becca", *sys.argv[1:]])
        if Path(sys.argv[0]).name == "becca"
        else None,
        "revision": revision(),
        # wall-clock ms/step on a shared machine includes waiting for a core when the load exceeds the cores
        "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "cores": os.cpu_count(),
    }
    return {"meta": meta, "cells": cells}


# Scoring and reporting -----------------------------------------------------------------------


def _ok(cells: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    return [c for c in cells if not c.get("error") and c.get("steps", 0) > 0]


def normalized_scores(cells: Sequence[dict[str, Any]]) -> list[float]:
    """Normalized score of each cell (NaN where random or expert is missing or they tie), in order."""
    good = _ok(cells)
    by_seed: dict[tuple[str, str, int], float] = {
        (c["world"], c["agent"], c["seed"]): c["last_half_mean"] for c in good
    }
    means: dict[tuple[str, str], float] = {}
    for key in {(c["world"], c["agent"]) for c in good}:
        means[key] = float(
            np.mean([c["last_half_mean"] for c in good if (c["world"], c["agent"]) == key])
        )
    scores = []
    for c in cells:
        if c.get("error") or c.get("steps", 0) == 0:
            scores.append(math.nan)
            continue
        low = by_seed.get((c["world"], "random", c["seed"]), means.get((c["world"], "random")))
        high = by_seed.get((c["world"], "expert", c["seed"]), means.get((c["world"], "expert")))
        if low is None or high is None or abs(high - low) < 1e-12:
            scores.append(math.nan)
        else:
            scores.append((c["last_half_mean"] - low) / (high - low))
    return scores


def _std(values: Sequence[float]) -> float:
    values = [v for v in values if not math.isnan(v)]
    return float(np.std(values, ddof=1)) if len(values) > 1 else math.nan


def _nanmean(values: Sequence[float]) -> float:
    values = [v for v in values if not math.isnan(v)]
    return float(np.mean(values)) if values else math.nan


def summarize(cells: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (world, agent), in the order they first appear among ``cells``.

    Each row has world, agent, seeds (runs that completed), last_half_mean and
    last_half_std (mean and sample std over seeds), normalized and normalized_std
    (likewise, see :func:`normalized_scores`), ms_per_step (median over runs),
    interrupted (runs cut short), errors (messages of runs that failed) and
    published (BECCA 0.6.2's score for the becca row of a world that has one, else None).
    """
    scores = normalized_scores(cells)
    groups: dict[tuple[str, str], list[int]] = defaultdict(list)
    for i, c in enumerate(cells):
        groups[(c["world"], c["agent"])].append(i)
    rows = []
    for (world, agent), indices in groups.items():
        good = [i for i in indices if not cells[i].get("error") and cells[i].get("steps", 0) > 0]
        lhm = [cells[i]["last_half_mean"] for i in good]
        norm = [scores[i] for i in good]
        rows.append(
            {
                "world": world,
                "agent": agent,
                "seeds": len(good),
                "last_half_mean": _nanmean(lhm),
                "last_half_std": _std(lhm),
                "normalized": _nanmean(norm),
                "normalized_std": _std(norm),
                "ms_per_step": float(np.median([cells[i]["ms_per_step"] for i in good]))
                if good
                else math.nan,
                "interrupted": sum(1 for i in good if cells[i].get("interrupted")),
                "errors": [cells[i]["error"] for i in indices if cells[i].get("error")],
                "published": PUBLISHED_0_6_2.get(world) if agent == "becca" else None,
            }
        )
    return rows


def _pm(mean: float, std: float, fmt: str) -> str:
    if math.isnan(mean):
        return "—"
    return format(mean, fmt) + ("" if math.isnan(std) else " ± " + format(std, ".3f"))


def table_markdown(cells: Sequence[dict[str, Any]], *, published: bool = True) -> str:
    """A markdown table of :func:`summarize`'s rows, with notes saying what each column is.

    ``published`` adds BECCA 0.6.2's published score beside ours on the becca rows.
    """
    rows = summarize(cells)
    head = ["world", "agent", "runs", "last-half reward", "normalized", "ms/step"]
    if published:
        head.append("BECCA 0.6.2 (published)")
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "|".join(["---"] * 2 + ["---:"] * (len(head) - 2)) + "|",
    ]
    for row in rows:
        runs = (
            str(row["seeds"])
            + (f" ({row['interrupted']} cut short)" if row["interrupted"] else "")
            + (f" ({len(row['errors'])} failed)" if row["errors"] else "")
        )
        cols = [
            row["world"],
            row["agent"],
            runs,
            _pm(row["last_half_mean"], row["last_half_std"], "+.3f"),
            _pm(row["normalized"], row["normalized_std"], ".2f"),
            "—" if math.isnan(row["ms_per_step"]) else f"{row['ms_per_step']:.3f}",
        ]
        if published:
            cols.append("" if row["published"] is None else f"{row['published']:.3f}")
        lines.append("| " + " | ".join(cols) + " |")
    lines += [
        "",
        "- *last-half reward*: mean reward per step over the second half of each run; mean ± sample standard deviation (ddof=1) over runs (seeds).",
        "- *normalized*: (agent − random) / (expert − random) per seed, against the same seed's random and expert runs "
        "(against their means over seeds where a seed's run is missing): 0 is chance, 1 is the expert; mean ± sample std over seeds.",
        "- *ms/step*: median over runs of each run's median wall-clock time per step, agent and world together.",
    ]
    if published:
        lines.append(
            "- *BECCA 0.6.2 (published)*: mean reward per step that BECCA 0.6.2 reported on its own versions of these worlds, "
            "for reference only: the protocol differs (theirs: train 1e4 steps, then test 1e4 steps; ours: the second half of one learning run)."
        )
    errors = [
        f"{c['world']}/{c['agent']} seed {c['seed']}: {c['error']}" for c in cells if c.get("error")
    ]
    if errors:
        lines += ["", "Failed runs:", *[f"- {e}" for e in errors]]
    return "\n".join(lines)


def plot_curves(cells: Sequence[dict[str, Any]], path: str | os.PathLike) -> Path:
    """Write a PNG of learning curves: one subplot per world, one line per agent.

    Each line is the mean over seeds of the runs' downsampled reward curves, with a band
    from the minimum to the maximum over seeds. Runs cut short are left out.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good = [c for c in _ok(cells) if c.get("curve") and c["steps"] == c["steps_requested"]]
    world_names = list(dict.fromkeys(c["world"] for c in good)) or ["(no runs)"]
    agent_names = list(dict.fromkeys(c["agent"] for c in good))
    colors = {a: f"C{i}" for i, a in enumerate(agent_names)}
    ncols = min(4, len(world_names))
    nrows = math.ceil(len(world_names) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4 * ncols, 3 * nrows), squeeze=False)
    for ax, world in zip(axes.flat, world_names):
        for agent in agent_names:
            runs = [c for c in good if c["world"] == world and c["agent"] == agent]
            if not runs:
                continue
            x = np.asarray(runs[0]["curve_steps"])
            ys = np.array([c["curve"] for c in runs if len(c["curve"]) == len(x)])
            ax.plot(x, ys.mean(axis=0), color=colors[agent], label=agent, lw=1.5)
            if len(ys) > 1:
                ax.fill_between(
                    x, ys.min(axis=0), ys.max(axis=0), color=colors[agent], alpha=0.2, lw=0
                )
        ax.set_title(world)
        ax.set_xlabel("step")
        ax.set_ylabel("mean reward per step")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(world_names) :]:
        ax.axis("off")
    if agent_names:
        axes.flat[0].legend(fontsize="small")
    seeds = len({c["seed"] for c in good})
    fig.suptitle(f"Learning curves: mean over {seeds} seed(s), band min–max over seeds")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _json_ready(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def write_outputs(bench: dict[str, Any], out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``results.json`` (meta, every cell, the summary rows), ``table.md`` and ``curves.png`` to ``out_dir``.

    NaN (a run that did not finish) is written as JSON null. Returns the three paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "results.json", "table": out / "table.md", "plot": out / "curves.png"}
    data = {"meta": bench["meta"], "cells": bench["cells"], "summary": summarize(bench["cells"])}
    paths["json"].write_text(json.dumps(_json_ready(data), indent=1) + "\n")
    paths["table"].write_text(table_markdown(bench["cells"]) + "\n")
    plot_curves(bench["cells"], paths["plot"])
    return paths


def write_doc(
    bench: dict[str, Any],
    *,
    section: str = "classic",
    doc: str | os.PathLike | None = None,
    figure: str | os.PathLike = DOC_FIGURE,
) -> None:
    """Write the table into section ``section`` of ``docs/benchmarks.md`` and the plot to ``figure``.

    The section says how the figures were made (worlds, agents, seeds, steps, command)
    and is stamped with the date and machine by :func:`testbed.benchdoc.update_section`.
    """

    doc = Path(doc) if doc is not None else benchdoc.DOC
    figure = Path(figure)
    figure.parent.mkdir(parents=True, exist_ok=True)
    plot_curves(bench["cells"], figure)
    meta = bench["meta"]
    command = meta.get("command") or (
        f"becca bench --worlds {' '.join(meta['worlds'])} --agents {' '.join(meta['agents'])} --seeds {len(meta['seeds'])} --steps {meta['steps']} --doc"
    )
    try:
        figure_ref = os.path.relpath(figure, doc.parent)
    except ValueError:
        figure_ref = str(figure)
    parts = [
        "## "
        + {"classic": "Classic worlds", "embodied": "Embodied and adapter worlds"}.get(
            section, section
        ),
        "",
        f"{len(meta['worlds'])} worlds x {len(meta['agents'])} agents x {len(meta['seeds'])} seeds, "
        f"{meta['steps']} steps per run, {meta['jobs']} parallel jobs, {meta['wall_seconds'] / 60:.1f} min wall-clock. "
        f"Made with `{command}` (testbed/bench.py)"
        + (f" at revision `{meta['revision']}`." if meta.get("revision") else "."),
    ]
    if meta.get("load_average") is not None:
        parts[-1] += (
            f" The 1-minute load average was {meta['load_average']:.1f} on {meta['cores']} cores when the run ended;"
            " above the number of cores the wall-clock ms/step include time spent waiting for a core."
        )
    if meta.get("interrupted"):
        parts += ["", "**The run was interrupted: the table holds only the runs that finished.**"]
    parts += ["", table_markdown(bench["cells"]), "", f"![learning curves]({figure_ref})"]
    benchdoc.update_section(section, "\n".join(parts), doc=doc)
