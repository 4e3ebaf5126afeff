"""bsuite's own scoring of a bsuite sweep's CSV logs: tables over agent seeds and bsuite's plots.

:func:`load` reads ``OUT/csv/<agent>-seed<seed>/`` with bsuite's loader
(``bsuite.logging.csv_load.load_bsuite``); :func:`score_runs` scores each run with
``bsuite.experiments.summary_analysis`` (per experiment, as bsuite does, and per id, by
the experiment's own score function on that id's rows alone); :func:`summarize` gives the
median and the spread (min, max) over seeds of each agent; :func:`write_report` writes
``scores.csv``, ``summary.md``, and bsuite's radar (``radar.png``, capability scores by
tag, median over seeds) and bar plot (``bar.png``, each experiment's median score by
agent).

**pandas.** bsuite 0.3.6 was written against pandas 1. Two of its calls fail under pandas
2, and :func:`patch_bsuite_for_pandas2` (called by everything here, once) is the one
place where that is handled: deep_sea's ``find_solution`` (which scores deep_sea and
deep_sea_stochastic) calls ``Series.append``, which pandas 2 removed, so the method is
given back as ``pd.concat([self, other])``, what it did; and the radar's ``_radar``
averages every column by tag, the agent's name included (pandas 2 raises on strings),
so it is handed only the tag and score columns.
"""

from __future__ import annotations

import logging
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .bsuite_sweep import CSV_DIR, read_runs

SCORES, SUMMARY, RADAR, BAR = "scores.csv", "summary.md", "radar.png", "bar.png"
_PATCHED = False


def patch_bsuite_for_pandas2() -> None:
    """Make bsuite 0.3.6's analysis run under pandas 2 (see the module docstring); idempotent."""
    global _PATCHED
    if _PATCHED:
        return
    import pandas as pd
    from bsuite.experiments import summary_analysis

    if not hasattr(pd.Series, "append"):

        def append(self, other):
            return pd.concat([self, other])

        pd.Series.append = append
    radar = summary_analysis._radar

    def numeric_radar(df, *args, **kwargs):
        return radar(df[["tag", "score"]], *args, **kwargs)

    summary_analysis._radar = numeric_radar
    _PATCHED = True


def run_dirs(out: str | Path) -> dict[str, Path]:
    """``"<agent>|<seed>"`` -> the directory of that agent's CSV logs from that seed."""
    root = Path(out) / CSV_DIR
    dirs = {}
    for path in sorted(root.glob("*-seed*")):
        if path.is_dir() and any(path.glob("*.csv")):
            agent, _, seed = path.name.rpartition("-seed")
            dirs[f"{agent}|{seed}"] = path
    return dirs


def load(out: str | Path):
    """bsuite's DataFrame of every CSV log under ``out`` with columns ``agent`` and ``seed`` added."""
    patch_bsuite_for_pandas2()
    from bsuite.logging import csv_load

    dirs = run_dirs(out)
    if not dirs:
        raise ValueError(f"no bsuite CSV logs under {Path(out) / CSV_DIR}; run the ids first")
    df, _ = csv_load.load_bsuite({name: str(path) for name, path in dirs.items()})
    df["agent"] = df["agent_name"].str.split("|").str[0]
    df["seed"] = df["agent_name"].str.split("|").str[1].astype(int)
    return df


def score_runs(df) -> tuple[Any, Any, Any]:
    """(per experiment, per id, per tag) score DataFrames, one row per run (agent, seed).

    Per experiment and per tag are bsuite's ``bsuite_score`` and ``ave_score_by_tag``;
    per id is the experiment's score function on that id's rows alone (so deep_sea/5's
    score is whether size 20 was solved).
    """
    patch_bsuite_for_pandas2()
    import pandas as pd
    from bsuite.experiments import summary_analysis as sa

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        experiments = sa.bsuite_score(df, ["agent_name"])
        tags = sa.ave_score_by_tag(experiments, ["agent_name"])
        rows = []
        for (name, bsuite_id), rows_df in df.groupby(["agent_name", "bsuite_id"]):
            info = sa.BSUITE_INFO[rows_df["bsuite_env"].iloc[0]]
            finished = bool(rows_df["episode"].max() >= info.episode)
            rows.append(
                {"agent_name": name, "bsuite_id": bsuite_id, "score": float(info.score(rows_df)),
                 "finished": finished, "episodes": int(rows_df["episode"].max())}
            )  # fmt: skip
    ids = pd.DataFrame(rows)
    for frame in (experiments, tags, ids):
        frame["agent"] = frame["agent_name"].str.split("|").str[0]
        frame["seed"] = frame["agent_name"].str.split("|").str[1].astype(int)
    return experiments, ids, tags


def summarize(frame, key: str) -> list[dict[str, Any]]:
    """Median, min, max and seeds of ``score`` over seeds, by (``key``, agent)."""
    rows = []
    for (name, agent), group in frame.groupby([key, "agent"]):
        scores = group["score"].astype(float).to_numpy()
        finished = group["finished"].astype(bool) if "finished" in group else None
        rows.append(
            {
                key: name,
                "agent": agent,
                "median": float(np.nanmedian(scores)) if np.isfinite(scores).any() else math.nan,
                "min": float(np.nanmin(scores)) if np.isfinite(scores).any() else math.nan,
                "max": float(np.nanmax(scores)) if np.isfinite(scores).any() else math.nan,
                "seeds": sorted(int(s) for s in group["seed"]),
                "finished": None if finished is None else int(finished.sum()),
            }
        )
    return rows


def markdown(rows: list[dict[str, Any]], key: str, agents: list[str]) -> str:
    """A table of ``rows`` (:func:`summarize`): one line per ``key``, one column per agent,
    each cell ``median (min-max)``, with the number of seeds and unfinished runs noted."""
    by = {(r[key], r["agent"]): r for r in rows}
    names = list(dict.fromkeys(r[key] for r in rows))
    lines = [f"| {key} | " + " | ".join(agents) + " |", "|---" * (len(agents) + 1) + "|"]
    for name in names:
        cells = []
        for agent in agents:
            r = by.get((name, agent))
            if r is None or math.isnan(r["median"]):
                cells.append("-")
                continue
            cell = f"{r['median']:.2f}"
            if len(r["seeds"]) > 1:
                cell += f" ({r['min']:.2f}-{r['max']:.2f})"
            unfinished = len(r["seeds"]) - r["finished"] if r["finished"] is not None else 0
            if unfinished:
                cell += f", {unfinished} unfinished"
            cells.append(cell)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(out: str | Path, title: str = "bsuite") -> dict[str, Path]:
    """Score every run under ``out``; write ``scores.csv``, ``summary.md``, ``radar.png`` and ``bar.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    from bsuite.experiments import summary_analysis as sa

    out = Path(out)
    df = load(out)
    experiments, ids, tags = score_runs(df)
    agents = list(dict.fromkeys(sorted(ids["agent"], key=_agent_order)))
    ids_rows = summarize(ids, "bsuite_id")
    experiment_rows = summarize(experiments, "bsuite_env")
    tag_rows = summarize(tags.dropna(subset=["score"]), "tag")
    scores = pd.concat(
        [
            ids.assign(level="id", name=ids["bsuite_id"]),
            experiments.assign(level="experiment", name=experiments["bsuite_env"]),
            tags.assign(level="tag", name=tags["tag"]),
        ]
    )[["level", "name", "agent", "seed", "score", "finished"]]
    scores.to_csv(out / SCORES, index=False)
    seeds = sorted({int(s) for s in ids["seed"]})
    text = (
        f"# {title}\n\nbsuite scores (1 is solved), median over agent seeds {seeds} "
        "(min-max in brackets).\n\n## By capability\n\n" + markdown(tag_rows, "tag", agents)
        + "\n\n## By experiment\n\n" + markdown(experiment_rows, "bsuite_env", agents)
        + "\n\n## By id\n\n" + markdown(ids_rows, "bsuite_id", agents)
        + "\n\n## Cost\n\n" + cost_markdown(out, agents) + "\n"
    )  # fmt: skip
    (out / SUMMARY).write_text(text)
    paths = {"scores": out / SCORES, "summary": out / SUMMARY}
    fonts = logging.getLogger("matplotlib.font_manager")  # the radar asks for a serif font
    level = fonts.level
    fonts.setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        median_tags = pd.DataFrame(
            [{"agent": r["agent"], "tag": r["tag"], "score": r["median"]} for r in tag_rows]
        )
        if not median_tags.empty:
            sa.bsuite_radar_plot(median_tags, ["agent"])
            plt.savefig(out / RADAR, bbox_inches="tight")
            plt.close("all")
            paths["radar"] = out / RADAR
        median_experiments = (
            experiments.groupby(["bsuite_env", "agent"])
            .agg(score=("score", "median"), finished=("finished", "all"))
            .reset_index()
        )
        median_experiments["type"] = [
            sa.BSUITE_INFO[e].type for e in median_experiments["bsuite_env"]
        ]
        median_experiments["tags"] = [
            str(sa.BSUITE_INFO[e].tags) for e in median_experiments["bsuite_env"]
        ]
        plot = sa.bsuite_bar_plot_compare(median_experiments, ["agent"])
        plot.save(out / BAR, verbose=False, dpi=60)
        paths["bar"] = out / BAR
    fonts.setLevel(level)
    return paths


def doc_markdown(out: str | Path, command: str) -> str:
    """The section of docs/benchmarks.md for the sweep in ``out`` (its ``summary.md``, which
    :func:`write_report` wrote): the command, the revisions and dates its runs had, the tables."""
    runs = read_runs(out)
    revisions = sorted({r["revision"] for r in runs if r["revision"]})
    dates = sorted(r["date"] for r in runs if r["date"])
    body = (Path(out) / SUMMARY).read_text().split("\n", 2)[2].replace("\n## ", "\n### ")
    when = f"runs ended {dates[0]} to {dates[-1]}" if dates else "no runs recorded"
    return (
        f"## bsuite\n\n`{command}`: revision {', '.join(revisions) or 'unknown'}; {when}; "
        "each run on one core under `nice -n 10`, beside other work. How the bsuite: worlds "
        "encode observations, choose actions and scale rewards, and the DQN and PPO settings: "
        "[ecosystem.md](ecosystem.md#bsuite). Radar: [figures/bsuite-radar.png]"
        "(figures/bsuite-radar.png); bar plot of the same run, per experiment: "
        "[figures/bsuite-bar.png](figures/bsuite-bar.png).\n\n" + body
    )


def cost_markdown(out: str | Path, agents: list[str]) -> str:
    """Each id's median steps and wall seconds over the complete runs of each agent (``runs.csv``),
    each agent's cost of a step over all of them, and what bsuite's whole sweep would cost it."""
    from worlds.bsuite_adapter import _sweep, max_steps

    runs = [r for r in read_runs(out) if r["complete"] == "True" and not r["error"]]
    lines = ["| bsuite_id | " + " | ".join(f"{a} steps, s" for a in agents) + " |"]
    lines.append("|---" * (len(agents) + 1) + "|")
    ids = list(dict.fromkeys(r["bsuite_id"] for r in runs))
    for bsuite_id in ids:
        cells = []
        for agent in agents:
            mine = [r for r in runs if r["bsuite_id"] == bsuite_id and r["agent"] == agent]
            if not mine:
                cells.append("-")
                continue
            steps = np.median([int(r["steps"]) for r in mine])
            wall = np.median([float(r["wall_seconds"]) for r in mine])
            cells.append(f"{steps:,.0f}, {wall:,.0f}")
        lines.append(f"| {bsuite_id} | " + " | ".join(cells) + " |")
    bound = sum(max_steps(i) for i in _sweep().SWEEP)
    notes = []
    for agent in agents:
        mine = [r for r in runs if r["agent"] == agent]
        steps = sum(int(r["steps"]) for r in mine)
        if steps:
            per_step = sum(float(r["wall_seconds"]) for r in mine) / steps
            cpu = sum(float(r["cpu_seconds"]) for r in mine) / steps
            notes.append(
                f"- {agent}: {per_step * 1e3:.3f} ms wall and {cpu * 1e3:.3f} ms CPU a step (over "
                f"{len(mine)} runs, {steps:,} steps); the full set's {bound:,} steps at most "
                f"(bsuite's episodes x the longest episode) would take at most "
                f"{bound * per_step / 3600:,.1f} h a seed on one core at that wall time."
            )
    return "\n".join(lines) + ("\n\n" + "\n".join(notes) if notes else "")


def _agent_order(agent: str) -> tuple[int, str]:
    order = ("becca", "becca-paper", "random", "qlearning", "dqn", "ppo")
    return (order.index(agent) if agent in order else len(order), agent)
