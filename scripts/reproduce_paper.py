"""Reproduce the paper's mural experiment (Figs. 4 and 5) with BECCA in the MuJoCo mural world.

Runs BECCA (:class:`becca.Agent`), a random agent and the world's expert on
``worlds.make("mural")`` for ``--steps`` steps (default 10,000) from each of
``--seeds`` seeds (default 5), in parallel over the machine's cores, then

- draws ``docs/figures/fig4_mural.png``: (a) the reward as a function of gaze,
  (b) the mural with the field of view, (c) BECCA's gaze history (first seed) with
  the rewarded band, (d) average reward per step over time, BECCA against random
  and the expert;
- draws ``docs/figures/fig5_features.png``: (a) the field of view on the mural,
  (b) the camera frame, (c) its 5x5 pixelization, (d) each feature BECCA created
  (first seed) drawn as the 5x5 image it responds to, (e) the reward BECCA expects
  from each feature;
- writes section "paper" of docs/benchmarks.md: BECCA's and random's average reward
  over the first and the sixth tenth of the run (steps 0-1000 and 5000-6000 for
  10,000 steps; the paper's claim is that it roughly doubles by step 6,000) and the
  normalized score ``(agent - random) / (expert - random)`` over the last tenth,
  median over seeds (target 0.8).

Usage::

    python scripts/reproduce_paper.py                      # the full experiment
    python scripts/reproduce_paper.py --steps 2000 --seeds 2 --no-doc   # a quick check

World and agent seeds are derived from each run seed by
:func:`testbed.bench.split_seed`, so they draw independent streams.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from testbed import benchdoc

import becca  # noqa: E402
from becca.baselines import make_agent  # noqa: E402
from testbed.bench import learning_curve, split_seed  # noqa: E402
from worlds.render import ensure_backend  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
FIGURES = REPO / "docs" / "figures"
KINDS = ("becca", "random", "expert")
N_OBSERVATIONS = 50  # 25 pixels, then their 25 complements
COLOURS = {"becca": "tab:blue", "random": "tab:gray", "expert": "tab:green"}


class GazeRecorder(becca.Callback):
    """Records the gaze (wall units) after every step."""

    def __init__(self, steps: int) -> None:
        self.gaze = np.full(steps, np.nan)

    def on_step(self, step, agent, world) -> None:
        self.gaze[step.index] = world.state()["gaze_x"]


def run_one(kind: str, seed: int, steps: int, config_name: str, world_options: dict) -> dict:
    """One agent on the mural world from ``seed``: per-step rewards and gaze, and BECCA's features. Runs in a worker."""
    import worlds

    world_seed, agent_seed = split_seed(seed)
    with worlds.make("mural", **world_options) as world:
        config = becca.Config.paper() if config_name == "paper" else None
        agent = make_agent(kind, world, seed=agent_seed, config=config)
        recorder = GazeRecorder(steps)
        start = time.perf_counter()
        result = becca.run(agent, world, steps, seed=world_seed, callbacks=[recorder])
        seconds = time.perf_counter() - start
        out = {
            "kind": kind,
            "seed": seed,
            "rewards": result.rewards,
            "gaze": recorder.gaze,
            "seconds": seconds,
            "ms_per_step": result.ms_per_step,
        }
        if kind == "becca":
            out["features"], out["feature_message"] = _introspect(agent)
        return out


def _introspect(agent) -> tuple[dict | None, str | None]:
    """The agent's feature vectors and expected reward per feature, or a message saying what it lacks."""
    missing = [
        name
        for name in ("feature_vectors", "expected_reward_per_feature")
        if not callable(getattr(agent, name, None))
    ]
    if missing:
        return (
            None,
            f"{type(agent).__name__} has no {' or '.join(m + '()' for m in missing)}: Fig. 5d-e not drawn",
        )
    vectors = [np.asarray(v, dtype=float) for v in agent.feature_vectors()]
    expected = np.asarray(agent.expected_reward_per_feature(), dtype=float)
    return {
        "vectors": vectors,
        "expected_reward": expected,
        "n_actions": int(agent.n_actions),
    }, None


def pixel_weights(vectors: list[np.ndarray], n_actions: int, depth: int = 4) -> np.ndarray:
    """Each feature's weight on the 50 pixel-and-complement inputs, shape (n_features, 50).

    A feature's inputs are the observation (50), the previous action (``n_actions``)
    and the modified activity of lower features; a weight on a lower feature is
    expanded into that feature's own pixel weights, down to ``depth`` levels.
    """
    lower_start = N_OBSERVATIONS + n_actions
    direct = (
        np.array([v[:N_OBSERVATIONS] for v in vectors])
        if vectors
        else np.zeros((0, N_OBSERVATIONS))
    )
    weights = direct.copy()
    for _ in range(depth):
        expanded = direct.copy()
        for i, vector in enumerate(vectors):
            lower = vector[lower_start : lower_start + len(vectors)]
            if lower.size:
                expanded[i] += lower @ weights[: lower.size]
        weights = expanded
    return weights


def feature_image(weights: np.ndarray) -> np.ndarray:
    """The 5x5 image a feature responds to most: pixel weight minus complement weight, scaled to [0, 1] (0.5 = indifferent)."""
    contrast = weights[:25] - weights[25:]
    scale = np.abs(contrast).max()
    return (0.5 + 0.5 * contrast / scale if scale > 0 else np.full(25, 0.5)).reshape(5, 5)


def window_mean(rewards: np.ndarray, start: float, stop: float) -> float:
    """Mean reward over the steps from fraction ``start`` to ``stop`` of the run."""
    n = len(rewards)
    return float(
        np.mean(
            rewards[int(round(start * n)) : max(int(round(stop * n)), int(round(start * n)) + 1)]
        )
    )


def draw_fig4(world, runs: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    band = world.reward_band

    ax = axes[0, 0]
    gaze = np.linspace(0, 1, 1001)
    ax.plot(gaze, world.reward_function(gaze), color="k")
    ax.axvspan(
        world.gaze_low[0], world.gaze_high[0], color="tab:blue", alpha=0.08, label="reachable gaze"
    )
    ax.set(
        xlabel="gaze position (fraction of wall width)",
        ylabel="reward",
        title="a) reward as a function of gaze",
        ylim=(-0.1, 1.15),
    )
    ax.legend(loc="upper right", fontsize=8)

    ax = axes[0, 1]
    _draw_mural(ax, world, gaze_x=0.35)
    ax.set_title("b) the mural, the field of view and the gaze")

    ax = axes[1, 0]
    first = runs["becca"][0]
    steps = np.arange(1, len(first["gaze"]) + 1)
    ax.plot(steps, first["gaze"], ".", markersize=1.2, color=COLOURS["becca"])
    for edge in band:
        ax.axhline(edge, color="k", linewidth=0.6)
    ax.set(
        xlabel="time step",
        ylabel="gaze position",
        title=f"c) BECCA's gaze history (seed {first['seed']})",
        ylim=(world.gaze_low[0] - 0.02, world.gaze_high[0] + 0.02),
    )

    ax = axes[1, 1]
    for kind in KINDS:
        curves = np.array([learning_curve(run["rewards"], 50)[1] for run in runs[kind]])
        ends = learning_curve(runs[kind][0]["rewards"], 50)[0]
        ax.plot(
            ends,
            curves.mean(axis=0),
            color=COLOURS[kind],
            label=f"{kind} (mean of {len(curves)} seeds)",
        )
        if len(curves) > 1:
            ax.fill_between(
                ends,
                curves.min(axis=0),
                curves.max(axis=0),
                color=COLOURS[kind],
                alpha=0.15,
                linewidth=0,
            )
    ax.set(
        xlabel="time step",
        ylabel="average reward per step",
        title="d) average reward per time step",
        ylim=(-0.05, 1.05),
    )
    ax.legend(loc="center right", fontsize=8)

    fig.suptitle("Fig. 4: the one-dimensional visual tracking task (MuJoCo mural world)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _draw_mural(ax, world, gaze_x: float) -> None:
    import matplotlib.image as mpimg
    from matplotlib.patches import Rectangle

    ax.imshow(
        mpimg.imread(world.texture),
        extent=(0, 1, 0, 1),
        aspect=world.wall_size[1] / world.wall_size[0],
        cmap="gray",
    )
    half_view = world.half_view[0]
    ax.add_patch(
        Rectangle(
            (gaze_x - half_view, 0.005),
            2 * half_view,
            0.99,
            fill=False,
            edgecolor="tab:red",
            linewidth=2,
        )
    )
    ax.plot([gaze_x], [0.5], "+", color="tab:red", markersize=14, markeredgewidth=2)
    for edge in world.reward_band:
        ax.axvline(edge, color="tab:green", linestyle="--", linewidth=1)
    ax.set(xlabel="wall position (fraction of width)", yticks=[])


def draw_fig5(world, becca_run: dict, path: Path) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    features, message = becca_run.get("features"), becca_run.get("feature_message")
    vectors = features["vectors"] if features else []
    n_features = len(vectors)
    columns = max(6, min(12, n_features))
    rows = 0 if not n_features else int(np.ceil(n_features / columns))
    fig = plt.figure(figsize=(12, 6.5 + 1.2 * rows))
    grid = fig.add_gridspec(3 + rows, columns, height_ratios=[3] + [1.1] * rows + [0.2, 2.2])

    world.look_at(0.35)
    gaze_x = world.state()["gaze_x"]

    ax = fig.add_subplot(grid[0, : columns // 2])
    _draw_mural(ax, world, gaze_x)
    ax.set_title("a) the visual field spans part of the mural")
    ax = fig.add_subplot(grid[0, columns // 2 : columns // 2 + columns // 4])
    ax.imshow(world.render())
    ax.set(title=f"b) camera frame, {world.resolution}x{world.resolution}", xticks=[], yticks=[])
    ax = fig.add_subplot(grid[0, columns // 2 + columns // 4 :])
    ax.imshow(world.pixel_view(), cmap="gray", vmin=0, vmax=1)
    ax.set(title="c) pixelized to 5x5 by averaging", xticks=[], yticks=[])

    if n_features:
        images = [feature_image(w) for w in pixel_weights(vectors, features["n_actions"])]
        for i, image in enumerate(images):
            ax = fig.add_subplot(grid[1 + i // columns, i % columns])
            ax.imshow(image, cmap="gray", vmin=0, vmax=1)
            ax.set(xticks=[], yticks=[])
            ax.set_title(str(i + 1), fontsize=8)
        ax = fig.add_subplot(grid[2 + rows, :])
        expected = features["expected_reward"][:n_features]
        ax.bar(np.arange(1, len(expected) + 1), expected, color=COLOURS["becca"])
        ax.set(
            xlabel="feature number",
            ylabel="expected reward",
            title=f"d) the {n_features} features created (above; gray = indifferent), e) the reward expected from each",
        )
        ax.set_xlim(0.4, max(len(expected), 1) + 0.6)
    else:
        ax = fig.add_subplot(grid[2 + rows, :])
        ax.axis("off")
        ax.text(
            0.5,
            0.5,
            message or "BECCA created no features in this run",
            ha="center",
            va="center",
            fontsize=12,
        )
    fig.suptitle(
        f"Fig. 5: feature creation in the visual tracking task (seed {becca_run['seed']}, {len(becca_run['rewards'])} steps)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return message


def summarize(runs: dict, steps: int) -> tuple[str, dict]:
    """The markdown section and the numbers it states."""
    windows = {"early": (0.0, 0.1), "sixth": (0.5, 0.6), "last": (0.9, 1.0)}

    def span(name):
        a, b = windows[name]
        return f"{int(round(a * steps))}-{int(round(b * steps))}"

    means = {
        kind: {w: [window_mean(r["rewards"], *windows[w]) for r in runs[kind]] for w in windows}
        for kind in KINDS
    }
    normalized = []
    for b, r, e in zip(means["becca"]["last"], means["random"]["last"], means["expert"]["last"]):
        normalized.append((b - r) / (e - r) if e != r else float("nan"))
    med = {kind: {w: float(np.median(v)) for w, v in means[kind].items()} for kind in KINDS}
    ratio = (
        med["becca"]["sixth"] / med["becca"]["early"] if med["becca"]["early"] > 0 else float("nan")
    )
    ratio_random = (
        med["becca"]["sixth"] / med["random"]["sixth"]
        if med["random"]["sixth"] > 0
        else float("nan")
    )
    score = float(np.median(normalized))
    features = [len(r["features"]["vectors"]) for r in runs["becca"] if r.get("features")]
    ms = np.median([r["ms_per_step"] for r in runs["becca"]])
    n_seeds = len(runs["becca"])
    lines = [
        "## The paper's mural experiment (Figs. 4 and 5)",
        "",
        f"BECCA, a random agent and the world's expert on `mural` (MuJoCo, defaults: 5x5 pixels + complements, 8 actions, "
        f"±10% step noise, no jumps, no step cost), {steps} steps from each of {n_seeds} seeds, by `scripts/reproduce_paper.py`. "
        f"Average reward per step, median over seeds:",
        "",
        f"| agent | steps {span('early')} | steps {span('sixth')} | steps {span('last')} |",
        "|---|---:|---:|---:|",
    ]
    for kind in KINDS:
        lines.append(
            f"| {kind} | {med[kind]['early']:.3f} | {med[kind]['sixth']:.3f} | {med[kind]['last']:.3f} |"
        )
    lines += [
        "",
        f"- BECCA's reward over steps {span('sixth')} is {ratio:.2f}x its own over steps {span('early')} "
        f"and {ratio_random:.2f}x random's over the same steps (the paper: roughly doubled by step 6,000; target at least 2x).",
        f"- Normalized score (agent - random) / (expert - random) over steps {span('last')}: median {score:.3f} over seeds "
        f"(per seed: {', '.join(f'{x:.3f}' for x in normalized)}; target 0.8).",
        f"- Features created: {', '.join(map(str, features)) if features else 'not reported by the agent'} (the paper: 12).",
        f"- BECCA wall-clock cost: {ms:.2f} ms per step (agent and world), median over seeds.",
        "",
        "![Fig. 4](figures/fig4_mural.png)",
        "",
        "![Fig. 5](figures/fig5_features.png)",
    ]
    numbers = {
        "median": med,
        "ratio_early": ratio,
        "ratio_random": ratio_random,
        "normalized": normalized,
        "normalized_median": score,
        "features": features,
    }
    return "\n".join(lines), numbers


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=10_000, help="steps per run (default 10000)")
    parser.add_argument(
        "--seeds", type=int, default=5, help="number of seeds, 0..seeds-1 (default 5)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (default: one per core)",
    )
    parser.add_argument(
        "--config",
        choices=("default", "paper"),
        default="default",
        help="BECCA's Config: the project default or Config.paper()",
    )
    parser.add_argument(
        "--figures",
        type=Path,
        default=FIGURES,
        help=f"directory for the figures (default {FIGURES.relative_to(REPO)})",
    )
    parser.add_argument("--no-doc", action="store_true", help="do not write docs/benchmarks.md")
    args = parser.parse_args(argv)
    if args.steps < 100:
        parser.error(f"--steps must be at least 100, got {args.steps}")
    if not 1 <= args.seeds <= 100:
        parser.error(f"--seeds must be in [1, 100], got {args.seeds}")
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")

    ensure_backend()  # once here; the workers inherit MUJOCO_GL
    import worlds

    world_options: dict = {}
    jobs = [(kind, seed) for seed in range(args.seeds) for kind in KINDS]
    # The long BECCA runs first, so the short baselines fill in around them.
    jobs.sort(key=lambda job: job[0] != "becca")
    runs: dict[str, list] = {kind: [] for kind in KINDS}
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(args.workers, len(jobs)), mp_context=context) as pool:
        futures = [
            pool.submit(run_one, kind, seed, args.steps, args.config, world_options)
            for kind, seed in jobs
        ]
        for future in futures:
            run = future.result()
            runs[run["kind"]].append(run)
            print(
                f"{run['kind']:7s} seed {run['seed']}: mean reward {run['rewards'].mean():.3f}, {run['ms_per_step']:.2f} ms/step, {run['seconds']:.0f} s",
                flush=True,
            )
    for kind in KINDS:
        runs[kind].sort(key=lambda run: run["seed"])
    print(f"all runs done in {time.perf_counter() - start:.0f} s")

    args.figures.mkdir(parents=True, exist_ok=True)
    with worlds.make("mural", **world_options) as world:
        draw_fig4(world, runs, args.figures / "fig4_mural.png")
        message = draw_fig5(world, runs["becca"][0], args.figures / "fig5_features.png")
    if message:
        print(message)
    print(f"wrote {args.figures / 'fig4_mural.png'} and {args.figures / 'fig5_features.png'}")

    markdown, numbers = summarize(runs, args.steps)
    print(markdown)
    if not args.no_doc:
        benchdoc.update_section("paper", markdown)
        print(f"wrote section 'paper' of {benchdoc.DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
