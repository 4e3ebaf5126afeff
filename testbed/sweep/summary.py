"""Summaries of a sweep's table: rows per setting, a markdown table and the plot of score against each swept setting."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import bench
from .spec import _canonical, _is_number
from .table import _text


def _settings_text(row: dict[str, Any]) -> str:
    items = [f"{k}={_text(v)}" for k, v in {**row["options"], **(row["config"] or {})}.items()]
    return ", ".join(items) or "(defaults)"


def summary_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per combination of settings other than the seed (reference runs left out), in order.

    Each has world, agent, steps, settings (options and config overrides as text), runs
    (that finished), failed, last_half_mean/last_half_std and normalized/normalized_std
    (mean and sample std over seeds) and ms_per_step (median over runs).
    """
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        if not row["reference"]:
            groups.setdefault(
                _canonical(
                    [row["world"], row["agent"], row["steps"], row["options"], row["config"]]
                ),
                [],
            ).append(row)
    summary = []
    for members in groups.values():
        good = [r for r in members if not r["error"]]
        first = members[0]
        summary.append(
            {
                "world": first["world"], "agent": first["agent"], "steps": first["steps"], "settings": _settings_text(first),
                "runs": len(good), "failed": len(members) - len(good),
                "last_half_mean": bench._nanmean([r["last_half_mean"] for r in good]), "last_half_std": bench._std([r["last_half_mean"] for r in good]),
                "normalized": bench._nanmean([r["normalized"] for r in good]), "normalized_std": bench._std([r["normalized"] for r in good]),
                "ms_per_step": float(np.median([r["ms_per_step"] for r in good])) if good else math.nan,
            }
        )  # fmt: skip
    return summary


def summary_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of :func:`summary_rows`, with a note saying what the columns are."""
    lines = [
        "| world | agent | steps | settings | runs | last-half reward | normalized | ms/step |",
        "|---|---|---:|---|---:|---:|---:|---:|",
    ]
    for s in summary_rows(rows):
        runs = str(s["runs"]) + (f" ({s['failed']} failed)" if s["failed"] else "")
        ms = "—" if math.isnan(s["ms_per_step"]) else f"{s['ms_per_step']:.3f}"
        cols = [
            s["world"],
            s["agent"],
            str(s["steps"]),
            s["settings"],
            runs,
            bench._pm(s["last_half_mean"], s["last_half_std"], "+.3f"),
            bench._pm(s["normalized"], s["normalized_std"], ".2f"),
            ms,
        ]
        lines.append("| " + " | ".join(cols) + " |")
    lines += [
        "",
        "- *last-half reward*: mean reward per step over the second half of a run; *normalized*: (run − random) / (expert − random) against the "
        "random and expert runs of the same world, options, steps and seed. Both: mean ± sample std over seeds.",
    ]
    errors = [
        f"{r['world']}/{r['agent']} seed {r['seed']} ({_settings_text(r)}): {r['error']}"
        for r in rows
        if r["error"]
    ]
    if errors:
        lines += ["", "Failed runs:", *[f"- {e}" for e in errors]]
    return "\n".join(lines)


def swept_settings(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The settings that take more than one value among the non-reference rows: ``steps``,
    ``opt.NAME`` (world options) and ``cfg.NAME`` (config overrides), in order of appearance."""
    values: dict[str, set[str]] = {}
    for row in rows:
        if row["reference"]:
            continue
        values.setdefault("steps", set()).add(_canonical(row["steps"]))
        for prefix, table in (("opt.", row["options"]), ("cfg.", row["config"] or {})):
            for k, v in table.items():
                values.setdefault(prefix + k, set()).add(_canonical(v))
    return [name for name, seen in values.items() if len(seen) > 1]


def _setting(row: dict[str, Any], name: str) -> Any:
    if name in ("steps", "agent"):
        return row[name]
    prefix, key = name[:4], name[4:]
    table = row["options"] if prefix == "opt." else (row["config"] or {})
    return table.get(key, _MISSING)


_MISSING = object()


def plot_summary(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike, *, title: str | None = None
) -> Path:
    """Write a PNG: one panel per swept setting, the score against the setting's values.

    One line per world and agent. Each point is the mean over seeds of the seed's mean
    score over the other settings' values; the bar is ± the sample std over seeds and the
    dots are the seeds. The score is the normalized score, or the last-half reward in a
    panel where no normalized score exists (a world without an expert). With nothing
    swept but worlds and agents, one panel shows the score of each agent.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good = [r for r in rows if not r["reference"] and not r["error"]]
    settings = swept_settings(good) or ["agent"]
    ncols = min(3, len(settings))
    nrows = math.ceil(len(settings) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.5 * ncols, 3.4 * nrows), squeeze=False)
    for ax, name in zip(axes.flat, settings):
        members = [r for r in good if _setting(r, name) is not _MISSING]
        metric = (
            "normalized"
            if any(math.isfinite(r["normalized"]) for r in members)
            else "last_half_mean"
        )
        xs = sorted(
            {_canonical(_setting(r, name)) for r in members},
            key=lambda t: (
                not _is_number(json.loads(t)),
                json.loads(t) if _is_number(json.loads(t)) else t,
            ),
        )
        numeric = all(_is_number(json.loads(x)) for x in xs)
        positions = {x: (json.loads(x) if numeric else i) for i, x in enumerate(xs)}
        line_of = (
            (lambda r: r["world"]) if name == "agent" else (lambda r: f"{r['world']}, {r['agent']}")
        )
        lines = list(dict.fromkeys(line_of(r) for r in members))
        for n, label in enumerate(lines):
            ours = [r for r in members if line_of(r) == label]
            points = []
            for x in xs:
                per_seed: dict[int, list[float]] = {}
                for r in ours:
                    if _canonical(_setting(r, name)) == x and math.isfinite(r[metric]):
                        per_seed.setdefault(r["seed"], []).append(r[metric])
                seed_means = [float(np.mean(v)) for v in per_seed.values()]
                if seed_means:
                    points.append((positions[x], seed_means))
            if not points:
                continue
            color = f"C{n % 10}"
            # categories: no line between them, and lines side by side so their bars do not overlap
            shift = 0.0 if numeric else 0.1 * (n - (len(lines) - 1) / 2)
            px = np.array([p for p, _ in points], dtype=float) + shift
            mean = np.array([np.mean(s) for _, s in points])
            std = np.array([np.std(s, ddof=1) if len(s) > 1 else 0.0 for _, s in points])
            ax.errorbar(
                px,
                mean,
                yerr=std,
                color=color,
                marker="o",
                ms=4,
                capsize=3,
                lw=1.5,
                ls="-" if numeric else "none",
                label=label,
            )
            for p, s in points:
                ax.scatter(np.full(len(s), p + shift), s, color=color, s=14, alpha=0.4, lw=0)
        if (
            numeric
            and len(xs) > 2
            and min(positions.values()) > 0
            and max(positions.values()) / min(positions.values()) >= 100
        ):
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(
                range(len(xs)),
                [_text(json.loads(x)) for x in xs],
                rotation=30 if len(xs) > 4 else 0,
            )
            ax.set_xlim(-0.5, len(xs) - 0.5)
        if metric == "normalized":
            for level in (0.0, 1.0):
                ax.axhline(level, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel(
            {"steps": "steps per run", "agent": "agent"}.get(
                name, name.replace("opt.", "world option ").replace("cfg.", "config ")
            )
        )
        ax.set_ylabel("normalized score" if metric == "normalized" else "last-half reward")
        ax.grid(alpha=0.3)
        if lines:
            ax.legend(fontsize="small")
    for ax in list(axes.flat)[len(settings) :]:
        ax.axis("off")
    seeds = len({r["seed"] for r in good})
    caption = f"mean over {seeds} seed(s), bars ± std over seeds, dots: seeds"
    fig.suptitle(f"{title}\n{caption}" if title else caption, fontsize="medium")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
