"""Reproduce the paper's mural experiment (Figs. 4 and 5) for the default agent and ``Config.paper()``.

For each config (``--config default``, ``paper`` or ``both``, the default), runs BECCA, a
random agent and the world's expert on ``worlds.make("mural")`` for ``--steps`` steps
(default 10,000) from each of ``--seeds`` seeds (default 5), in parallel over the
machine's cores, then

- draws ``fig4_mural.png`` (default) and ``fig4_mural_paper.png``: (a) the reward as a
  function of gaze, (b) the mural with the field of view, (c) BECCA's gaze history (first
  seed) with the rewarded band, (d) average reward per step over time, BECCA against random
  and the expert;
- draws ``fig5_features.png`` and ``fig5_features_paper.png``: (a) the field of view on the
  mural, (b) the camera frame, (c) its 5x5 pixelization, (d) each feature BECCA created
  (first seed) as the 5x5 image it responds to, (e) the reward BECCA expects from each
  (its reward map) beside the reward the reward-position function of Fig. 4a gives where
  the feature was active;
- records the stages of learning (:class:`LearningStages`): the step at which the first
  group nucleates, the step at which each feature is made, and the step at which the
  model first predicts well (:func:`predicts_well_step`); draws them for both configs in
  ``fig_stages.png``;
- keeps each config's numbers in ``paper_runs_<config>.json`` beside the figures (with the
  commit and date they were made at), and writes section "paper" of docs/benchmarks.md
  from both files, so one half can be run again without the other.

Usage::

    python scripts/reproduce_paper.py                          # both configs, 5 seeds each
    python scripts/reproduce_paper.py --config default         # the default half again
    python scripts/reproduce_paper.py --steps 2000 --seeds 2 --no-doc --figures out/  # a quick check

World and agent seeds are derived from each run seed by
:func:`testbed.bench.split_seed`, so they draw independent streams.
"""

from __future__ import annotations

import argparse
import datetime
import json
import multiprocessing
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import becca  # noqa: E402
from becca.baselines import make_agent  # noqa: E402
from testbed import benchdoc
from testbed.bench import learning_curve, revision, split_seed  # noqa: E402
from worlds.render import ensure_backend  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
FIGURES = REPO / "docs" / "figures"
KINDS = ("becca", "random", "expert")
CONFIGS = ("default", "paper")
LABELS = {"default": "default Config()", "paper": "Config.paper()"}
N_OBSERVATIONS = 50  # 25 pixels, then their 25 complements
COLOURS = {"becca": "tab:blue", "random": "tab:gray", "expert": "tab:green"}
CONFIG_COLOURS = {"default": "tab:blue", "paper": "tab:orange"}
# Windows of the run, as fractions of it: for 10,000 steps, steps 0-1000, 5000-6000, 9000-10000.
WINDOWS = {"early": (0.0, 0.1), "sixth": (0.5, 0.6), "last": (0.9, 1.0)}
# "The model predicts well": its accuracy over the last ACCURACY_WINDOW steps first reaches WELL
# of the accuracy it has over the last FINAL_SPAN steps of the run. The rolling accuracy is
# defined once half the window's steps had a prediction, so the step is found to within about
# ACCURACY_WINDOW / 2 steps after the first prediction.
ACCURACY_WINDOW = 100
WELL = 0.9
FINAL_SPAN = 2000


def make_config(name: str) -> becca.Config:
    """The BECCA config called ``name``: ``"default"`` is ``Config()``, ``"paper"`` ``Config.paper()``."""
    if name not in CONFIGS:
        raise ValueError(f"config must be one of {CONFIGS}, got {name!r}")
    return becca.Config.paper() if name == "paper" else becca.Config()


def figure_names(config: str) -> dict[str, str]:
    """File names of a config's figures and numbers (the default keeps the historic names)."""
    suffix = "" if config == "default" else f"_{config}"
    return {
        "fig4": f"fig4_mural{suffix}.png",
        "fig5": f"fig5_features{suffix}.png",
        "json": f"paper_runs_{config}.json",
    }


class GazeRecorder(becca.Callback):
    """Records the gaze (wall units) after every step."""

    def __init__(self, steps: int) -> None:
        self.gaze = np.full(steps, np.nan)

    def on_step(self, step, agent, world) -> None:
        self.gaze[step.index] = world.state()["gaze_x"]


def predicted_effect(agent) -> int | None:
    """What the agent's model predicts it will attend to next, or None when no pair applies.

    Read from the model after a step, for the action just chosen and the working memory
    just formed, which are the cause of the next step's transition: among the pairs whose
    cause holds this action, each effect weighs log(count + 1) x cosine(the pair's
    working-memory part, working memory) summed over its pairs (the weight of the paper's
    step 4.2), and the heaviest effect is the prediction. Uses only ``Agent.model_pairs``,
    ``Agent.working_memory`` and the learner's ``previous_action``; reads, never changes.
    """
    action = getattr(agent.learner, "previous_action", None)
    pairs = agent.model_pairs()
    wm = agent.working_memory
    norm = float(np.linalg.norm(wm))
    same = np.flatnonzero(pairs["action"] == action)
    if same.size == 0 or norm == 0:
        return None
    causes = pairs["cause"][same][:, : wm.size]
    cosine = causes @ wm / np.maximum(np.linalg.norm(causes, axis=1) * norm, 1e-12)
    weight = np.log(pairs["count"][same] + 1.0) * np.maximum(cosine, 0.0)
    if weight.max() <= 0:
        return None
    return int(np.argmax(np.bincount(pairs["effect"][same], weights=weight)))


class LearningStages(becca.Callback):
    """The stages of learning of one BECCA run, read from the agent after every step.

    Records the step at which each group nucleated (``group_steps``) and each feature was
    made (``feature_steps``); whether the model's prediction (:func:`predicted_effect`)
    of what the learner attends to named it (``hits``, NaN when there was nothing to
    compare) and whether the attended input was the same as the step before (``repeats``,
    the accuracy of predicting that nothing changes); and, for the reward map, each created
    feature's activity-weighted sum of the reward-position function at the gaze where it
    was active (``position_reward / position_weight``: the reward Fig. 4a implies for it).
    Read-only: it changes nothing in the agent.
    """

    def __init__(self, steps: int) -> None:
        self.group_steps: list[int] = []
        self.feature_steps: list[int] = []
        self.hits = np.full(steps, np.nan)
        self.repeats = np.full(steps, np.nan)
        self.position_reward = np.zeros(0)
        self.position_weight = np.zeros(0)
        self._prediction: int | None = None
        self._attended: int | None = None
        self._gaze: float | None = None

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self._gaze = float(world.state()["gaze_x"])

    def on_step(self, step, agent, world) -> None:
        t = step.index
        while len(self.group_steps) < agent.n_groups:
            self.group_steps.append(t)
        while len(self.feature_steps) < agent.n_features:
            self.feature_steps.append(t)
        attended = agent.attended_input
        if attended is not None and self._prediction is not None:
            self.hits[t] = float(attended == self._prediction)
        if attended is not None and self._attended is not None:
            self.repeats[t] = float(attended == self._attended)
        self._attended = attended
        self._prediction = predicted_effect(agent)
        # The features active at this step were computed from the view at the gaze before it.
        activity = agent.feature_activity
        if activity.size > self.position_weight.size:
            grow = activity.size - self.position_weight.size
            self.position_reward = np.concatenate([self.position_reward, np.zeros(grow)])
            self.position_weight = np.concatenate([self.position_weight, np.zeros(grow)])
        self.position_reward[: activity.size] += activity * float(world.reward_function(self._gaze))
        self.position_weight[: activity.size] += activity
        self._gaze = float(world.state()["gaze_x"])

    def position_expected_reward(self) -> np.ndarray:
        """Per feature, the reward-position function averaged over where it was active (NaN: never)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(
                self.position_weight > 0, self.position_reward / self.position_weight, np.nan
            )


def rolling_accuracy(hits: np.ndarray, window: int = ACCURACY_WINDOW) -> np.ndarray:
    """At each step, the fraction of hits among the last ``window`` steps that had a prediction
    (NaN until at least half of them had one)."""
    hits = np.asarray(hits, dtype=float)
    known = ~np.isnan(hits)
    ones = np.ones(window)
    total = np.convolve(np.where(known, hits, 0.0), ones)[: hits.size]
    count = np.convolve(known.astype(float), ones)[: hits.size]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count >= window / 2, total / count, np.nan)


def predicts_well_step(hits: np.ndarray) -> tuple[int | None, float]:
    """When the model first predicts well, and its final accuracy.

    "Predicts well" is defined relative to what the model reaches: the first step at which
    its accuracy over the last ``ACCURACY_WINDOW`` predictions is at least ``WELL`` (90%) of
    its accuracy over the last ``FINAL_SPAN`` steps of the run. Returns (step or None, final
    accuracy, NaN when it made no predictions then).
    """
    hits = np.asarray(hits, dtype=float)
    tail = hits[-FINAL_SPAN:]
    if np.isnan(tail).all():
        return None, float("nan")
    final = float(np.nanmean(tail))
    accuracy = rolling_accuracy(hits)
    reached = np.flatnonzero(np.nan_to_num(accuracy, nan=-1.0) >= WELL * final)
    return (int(reached[0]) if reached.size and final > 0 else None), final


def run_one(kind: str, seed: int, steps: int, config_name: str, world_options: dict) -> dict:
    """One agent on the mural world from ``seed``: per-step rewards and gaze; for BECCA also its
    features, reward map and stages of learning. Runs in a worker."""
    import worlds

    world_seed, agent_seed = split_seed(seed)
    with worlds.make("mural", **world_options) as world:
        agent = make_agent(kind, world, seed=agent_seed, config=make_config(config_name))
        recorder = GazeRecorder(steps)
        callbacks: list[becca.Callback] = [recorder]
        stages = LearningStages(steps) if kind == "becca" else None
        if stages is not None:
            callbacks.append(stages)
        start = time.perf_counter()
        result = becca.run(agent, world, steps, seed=world_seed, callbacks=callbacks)
        seconds = time.perf_counter() - start
        out = {
            "kind": kind,
            "seed": seed,
            "rewards": result.rewards,
            "gaze": recorder.gaze,
            "seconds": seconds,
            "ms_per_step": result.ms_per_step,
        }
        if stages is not None:
            out["features"], out["feature_message"] = _introspect(agent)
            out["groups"] = agent.n_groups
            out["stages"] = _stage_numbers(stages)
            if out["features"]:
                n = len(out["features"]["vectors"])
                implied = stages.position_expected_reward()
                out["features"]["position_reward"] = np.concatenate(
                    [implied, np.full(max(0, n - implied.size), np.nan)]
                )[:n]
        return out


def _stage_numbers(stages: LearningStages) -> dict:
    well, final = predicts_well_step(stages.hits)
    repeats = stages.repeats[-FINAL_SPAN:]
    accuracy = rolling_accuracy(stages.hits)
    ends = np.linspace(0, accuracy.size, min(100, accuracy.size) + 1).astype(int)[1:]
    return {
        "group_steps": stages.group_steps,
        "feature_steps": stages.feature_steps,
        "predicts_well": well,
        "final_accuracy": final,
        "final_repeat_rate": float(np.nanmean(repeats)) if (~np.isnan(repeats)).any() else None,
        "accuracy_curve": [ends.tolist(), [_num(accuracy[e - 1]) for e in ends]],
    }


def _num(x) -> float | None:
    """A JSON-ready float: None for NaN."""
    x = float(x)
    return None if np.isnan(x) else x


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


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_fig4(world, runs: dict, path: Path, label: str) -> None:
    plt = _pyplot()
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
        title="d) average reward per time step (band: min to max over seeds)",
        ylim=(-0.05, 1.05),
    )
    ax.legend(loc="center right", fontsize=8)

    fig.suptitle(f"Fig. 4: the one-dimensional visual tracking task (MuJoCo mural), BECCA {label}")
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


def draw_fig5(world, becca_run: dict, path: Path, label: str) -> str | None:
    plt = _pyplot()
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
        numbers = np.arange(1, n_features + 1)
        expected = features["expected_reward"][:n_features]
        ax.bar(numbers, expected, color=COLOURS["becca"], label="reward map (BECCA's expectation)")
        implied = features.get("position_reward")
        if implied is not None:
            ax.plot(
                numbers,
                implied,
                "D",
                color="k",
                markersize=5,
                label="reward-position function (Fig. 4a) where the feature was active",
            )
        ax.set(
            xlabel="feature number",
            ylabel="expected reward",
            ylim=(min(0.0, float(np.nanmin(expected)) - 0.05), 1.1),
            title=f"d) the {n_features} features created (above; gray = indifferent), e) the reward expected from each",
        )
        ax.legend(loc="upper right", fontsize=8)
        ax.set_xlim(0.4, max(n_features, 1) + 0.6)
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
        f"Fig. 5: feature creation in the visual tracking task, BECCA {label} "
        f"(seed {becca_run['seed']}, {len(becca_run['rewards'])} steps)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return message


def draw_stages(results: dict, path: Path) -> None:
    """The stages of learning of each config side by side: per seed, when groups nucleated, when
    features were made and when the model first predicted well (top); the model's rolling
    accuracy (bottom)."""
    plt = _pyplot()
    configs = [c for c in CONFIGS if c in results]
    fig, axes = plt.subplots(
        2, len(configs), figsize=(6.5 * len(configs), 6.5), squeeze=False, sharex="col"
    )
    for column, config in enumerate(configs):
        result = results[config]
        seeds = result["becca"]
        ax = axes[0, column]
        for row, run in enumerate(seeds):
            stages = run["stages"]
            ax.plot(
                stages["feature_steps"],
                np.full(len(stages["feature_steps"]), row),
                "|",
                color="tab:blue",
                markersize=12,
                label="feature made" if row == 0 else None,
            )
            ax.plot(
                stages["group_steps"][:1],
                [row] * len(stages["group_steps"][:1]),
                "v",
                color="tab:red",
                markersize=9,
                label="first group nucleates" if row == 0 else None,
            )
            if stages["predicts_well"] is not None:
                ax.plot(
                    [stages["predicts_well"]],
                    [row],
                    "*",
                    color="tab:green",
                    markersize=13,
                    label="model predicts well" if row == 0 else None,
                )
        ax.set(
            yticks=range(len(seeds)),
            yticklabels=[f"seed {run['seed']}" for run in seeds],
            ylim=(-0.7, len(seeds) - 0.3),
            xlim=(0, result["steps"]),
            title=f"{LABELS[config]} (commit {result['commit']}, {result['date']})",
        )
        ax.legend(loc="lower right", fontsize=8)
        ax = axes[1, column]
        for run in seeds:
            ends, accuracy = run["stages"]["accuracy_curve"]
            ax.plot(ends, [np.nan if a is None else a for a in accuracy], color="tab:green", lw=0.9)
        ax.set(
            xlabel="time step",
            ylabel=f"model accuracy, last {ACCURACY_WINDOW} steps",
            ylim=(0, 1.02),
            title="the model's prediction of the next attended input (one line per seed)",
        )
    fig.suptitle("Stages of learning on mural: groups, features, model")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- Numbers ----------------------------------------------------------------------------------


def git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


def config_result(config: str, runs: dict, steps: int) -> dict:
    """The JSON-ready numbers of one config's runs: per-seed window means, curves, features,
    reward map and stages, with the commit and date they were made at."""

    def windows(run):
        return {w: window_mean(run["rewards"], *WINDOWS[w]) for w in WINDOWS}

    out = {
        "config": config,
        "fields": make_config(config).to_dict(),
        "steps": steps,
        "commit": revision(),
        "agent_commit": git("log", "-1", "--format=%h %cI", "--", "becca"),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": benchdoc.machine(),
        "load_average": round(os.getloadavg()[0], 1),
    }
    for kind in KINDS:
        out[kind] = []
        for run in runs[kind]:
            entry = {
                "seed": run["seed"],
                "windows": windows(run),
                "ms_per_step": run["ms_per_step"],
                "curve": [v.tolist() for v in learning_curve(run["rewards"], 100)],
            }
            if kind == "becca":
                features = run.get("features") or {}
                vectors = features.get("vectors", [])
                entry.update(
                    n_features=len(vectors),
                    n_groups=run["groups"],
                    reward_map=[
                        _num(x) for x in features.get("expected_reward", [])[: len(vectors)]
                    ],
                    position_reward=[_num(x) for x in features.get("position_reward", [])],
                    stages=run["stages"],
                )
            out[kind].append(entry)
    return out


def reward_map_agreement(entry: dict) -> tuple[float, float, int]:
    """How closely one run's reward map follows the reward-position function: Pearson r and
    mean absolute difference over the features that were active, and how many those are."""
    rm = np.array([np.nan if x is None else x for x in entry["reward_map"]], dtype=float)
    implied = np.array([np.nan if x is None else x for x in entry["position_reward"]], dtype=float)
    ok = ~(np.isnan(rm) | np.isnan(implied))
    if ok.sum() < 3 or rm[ok].std() == 0 or implied[ok].std() == 0:
        return (
            float("nan"),
            float(np.mean(np.abs(rm[ok] - implied[ok]))) if ok.any() else float("nan"),
            int(ok.sum()),
        )
    r = float(np.corrcoef(rm[ok], implied[ok])[0, 1])
    return r, float(np.mean(np.abs(rm[ok] - implied[ok]))), int(ok.sum())


def config_numbers(result: dict) -> dict:
    """The summary numbers of one config, medians over seeds."""
    med = {
        kind: {w: float(np.median([e["windows"][w] for e in result[kind]])) for w in WINDOWS}
        for kind in KINDS
    }
    normalized = [
        (b["windows"]["last"] - r["windows"]["last"])
        / (e["windows"]["last"] - r["windows"]["last"])
        for b, r, e in zip(result["becca"], result["random"], result["expert"])
    ]
    ratios = [
        b["windows"]["sixth"] / r["windows"]["sixth"] if r["windows"]["sixth"] > 0 else np.nan
        for b, r in zip(result["becca"], result["random"])
    ]
    becca_runs = result["becca"]
    first_group = [e["stages"]["group_steps"][0] for e in becca_runs if e["stages"]["group_steps"]]
    first_feature = [
        e["stages"]["feature_steps"][0] for e in becca_runs if e["stages"]["feature_steps"]
    ]
    to_feature = [
        e["stages"]["feature_steps"][0] - e["stages"]["group_steps"][0]
        for e in becca_runs
        if e["stages"]["group_steps"] and e["stages"]["feature_steps"]
    ]
    well = [e["stages"]["predicts_well"] for e in becca_runs]
    after = [
        w - e["stages"]["feature_steps"][0]
        for w, e in zip(well, becca_runs)
        if w is not None and e["stages"]["feature_steps"]
    ]
    agreement = [reward_map_agreement(e) for e in becca_runs]
    return {
        "median": med,
        "ratio_random": float(np.median(ratios)),
        "ratios": ratios,
        "ratio_early": med["becca"]["sixth"] / med["becca"]["early"]
        if med["becca"]["early"] > 0
        else float("nan"),
        "normalized": normalized,
        "normalized_median": float(np.median(normalized)),
        "features": [e["n_features"] for e in becca_runs],
        "groups": [e["n_groups"] for e in becca_runs],
        "first_group": first_group,
        "first_feature": first_feature,
        "to_feature": to_feature,
        "predicts_well": well,
        "after_feature": after,
        "accuracy": [e["stages"]["final_accuracy"] for e in becca_runs],
        "repeat_rate": [e["stages"]["final_repeat_rate"] for e in becca_runs],
        "agreement": agreement,
        "ms": float(np.median([e["ms_per_step"] for e in becca_runs])),
    }


def _list(values, fmt="{:d}") -> str:
    return ", ".join("-" if v is None or v != v else fmt.format(v) for v in values)


def _median(values) -> float:
    values = [v for v in values if v is not None and v == v]
    return float(np.median(values)) if values else float("nan")


def summarize(results: dict) -> tuple[str, dict]:
    """The markdown section for docs/benchmarks.md from the configs' results, and its numbers."""
    configs = [c for c in CONFIGS if c in results]
    numbers = {c: config_numbers(results[c]) for c in configs}
    steps = results[configs[0]]["steps"]

    def span(name):
        a, b = WINDOWS[name]
        return f"{int(round(a * steps)):,}-{int(round(b * steps)):,}"

    seeds = {c: len(results[c]["becca"]) for c in configs}
    header = "| | " + " | ".join(f"{LABELS[c]} ({seeds[c]} seeds)" for c in configs)
    lines = [
        "## The paper's mural experiment (Figs. 4 and 5), both configs",
        "",
        "BECCA with the default `Config()` and with `Config.paper()`, a random agent and the world's "
        f"expert on `mural` (MuJoCo, defaults: 5x5 pixels + complements, 8 actions, ±10% step noise, "
        f"no jumps, no step cost), {steps:,} steps from each seed, by `scripts/reproduce_paper.py` "
        "(both configs with one command). Medians over seeds; per-seed values in brackets. "
        "How `Config.paper()` reads each step of the paper, and what else the text allows: "
        "[docs/paper.md](paper.md).",
        "",
        header + " | the paper |",
        "|---|" + "---:|" * len(configs) + "---|",
    ]

    def row(name, cells, paper=""):
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {paper} |")

    for kind in KINDS:
        row(
            f"{kind}: reward per step, steps {span('early')} / {span('sixth')} / {span('last')}",
            [" / ".join(f"{numbers[c]['median'][kind][w]:.3f}" for w in WINDOWS) for c in configs],
        )
    row(
        f"BECCA against random over steps {span('sixth')}",
        [
            f"**{numbers[c]['ratio_random']:.2f}x** ({_list(numbers[c]['ratios'], '{:.2f}')})"
            for c in configs
        ],
        "roughly doubled after about 6,000 steps (target: at least 2x, median of 5 seeds)",
    )
    row(
        f"normalized score over steps {span('last')}",
        [
            f"{numbers[c]['normalized_median']:.2f} ({_list(numbers[c]['normalized'], '{:.2f}')})"
            for c in configs
        ],
        "not reported",
    )
    row(
        "features made",
        [
            f"{_median(numbers[c]['features']):.0f} ({_list(numbers[c]['features'])})"
            for c in configs
        ],
        "12",
    )
    row(
        "groups nucleated",
        [f"{_median(numbers[c]['groups']):.0f} ({_list(numbers[c]['groups'])})" for c in configs],
    )
    row(
        "first group nucleates at step",
        [
            f"{_median(numbers[c]['first_group']):,.0f} ({_list(numbers[c]['first_group'])})"
            for c in configs
        ],
        "after over 90% of the 6,000 steps (about 5,400 or later)",
    )
    row(
        "first feature, steps after the first group",
        [
            f"{_median(numbers[c]['to_feature']):.0f} ({_list(numbers[c]['to_feature'])})"
            for c in configs
        ],
        "within several steps",
    )
    row(
        "last feature made at step",
        [
            _list(
                [
                    e["stages"]["feature_steps"][-1] if e["stages"]["feature_steps"] else None
                    for e in results[c]["becca"]
                ]
            )
            for c in configs
        ],
        "learning of all kinds ongoing throughout",
    )
    row(
        "model predicts well (see below) at step",
        [
            f"{_median(numbers[c]['predicts_well']):,.0f} ({_list(numbers[c]['predicts_well'])})"
            for c in configs
        ],
    )
    row(
        "  ... steps after the first feature",
        [
            f"{_median(numbers[c]['after_feature']):,.0f} ({_list(numbers[c]['after_feature'])})"
            for c in configs
        ],
        "several hundred",
    )
    row(
        f"model accuracy over the last {FINAL_SPAN:,} steps (attended input repeats)",
        [
            f"{_median(numbers[c]['accuracy']):.2f} ({_median(numbers[c]['repeat_rate']):.2f})"
            for c in configs
        ],
    )
    row(
        "reward map against the reward-position function: Pearson r / mean abs. difference",
        [
            f"{_median([a[0] for a in numbers[c]['agreement']]):.2f} / "
            f"{_median([a[1] for a in numbers[c]['agreement']]):.2f} "
            f"(r per seed {_list([a[0] for a in numbers[c]['agreement']], '{:.2f}')})"
            for c in configs
        ],
        "corresponded closely (Fig. 5e)",
    )
    row("wall-clock, ms per step (agent and world)", [f"{numbers[c]['ms']:.2f}" for c in configs])
    lines += [
        "",
        "Stages of learning are read from the agent after every step (`LearningStages` in the script, "
        "read-only): a group's or feature's step is the step at which `agent.n_groups` or "
        "`agent.n_features` grew. *The model predicts well*: after each step the script asks the model "
        "what the learner will attend to next, given the action just chosen and the working memory "
        "(the effect whose pairs with that action weigh most, weight log(count + 1) x cosine(cause, "
        "working memory), the paper's step 4.2); the model predicts well from the first step at which "
        f"its accuracy over the last {ACCURACY_WINDOW} predictions reaches {WELL:.0%} of its accuracy "
        f"over the last {FINAL_SPAN:,} steps of the run. Beside that accuracy, in brackets, how often "
        "the attended input is the same as the step before (what predicting no change would score). "
        "The reward-position row compares, per feature of each run, the reward map with the "
        "reward-position function of Fig. 4a averaged over the gaze positions where the feature was "
        "active (weighted by its activity).",
        "",
        "| | " + " | ".join(LABELS[c] for c in configs) + " |",
        "|---|" + "---|" * len(configs),
        "| Fig. 4 | "
        + " | ".join(f"![Fig. 4, {LABELS[c]}](figures/{figure_names(c)['fig4']})" for c in configs)
        + " |",
        "| Fig. 5 | "
        + " | ".join(f"![Fig. 5, {LABELS[c]}](figures/{figure_names(c)['fig5']})" for c in configs)
        + " |",
        "",
        "![Stages of learning, both configs](figures/fig_stages.png)",
        "",
    ]
    for c in configs:
        r = results[c]
        lines.append(
            f"- {LABELS[c]}: run {r['date']} at commit `{r['commit']}` (last change to `becca/`: "
            f"`{r['agent_commit']}`), {r['machine']}, 1-minute load average {r['load_average']} "
            "when the runs ended (shared machine: the ms/step carry that noise)."
        )
    return "\n".join(lines), numbers


def run_config(config: str, steps: int, seeds: int, workers: int) -> dict:
    """All runs of one config, by kind, each list sorted by seed."""
    world_options: dict = {}
    jobs = [(kind, seed) for seed in range(seeds) for kind in KINDS]
    jobs.sort(key=lambda job: job[0] != "becca")  # the long BECCA runs first
    runs: dict[str, list] = {kind: [] for kind in KINDS}
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context) as pool:
        futures = [
            pool.submit(run_one, kind, seed, steps, config, world_options) for kind, seed in jobs
        ]
        for future in futures:
            run = future.result()
            runs[run["kind"]].append(run)
            stages = run.get("stages")
            learned = (
                f"; first group at step {_list(stages['group_steps'][:1])}, "
                f"{len(stages['feature_steps'])} features made at steps "
                f"{_list(stages['feature_steps'])}, model predicts well from step "
                f"{_list([stages['predicts_well']])}"
                if stages
                else ""
            )
            print(
                f"{config:7s} {run['kind']:7s} seed {run['seed']}: mean reward "
                f"{run['rewards'].mean():.3f}, {run['ms_per_step']:.2f} ms/step, "
                f"{run['seconds']:.0f} s{learned}",
                flush=True,
            )
    for kind in KINDS:
        runs[kind].sort(key=lambda run: run["seed"])
    return runs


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
        choices=("both", *CONFIGS),
        default="both",
        help="which BECCA config to run: the default Config(), Config.paper(), or both (default); "
        "the other's numbers are read from its paper_runs_<config>.json when it is there",
    )
    parser.add_argument(
        "--figures",
        type=Path,
        default=FIGURES,
        help=f"directory for the figures and numbers (default {FIGURES.relative_to(REPO)})",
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

    args.figures.mkdir(parents=True, exist_ok=True)
    configs = CONFIGS if args.config == "both" else (args.config,)
    results: dict[str, dict] = {}
    start = time.perf_counter()
    for config in configs:
        runs = run_config(config, args.steps, args.seeds, args.workers)
        names = figure_names(config)
        with worlds.make("mural") as world:
            draw_fig4(world, runs, args.figures / names["fig4"], LABELS[config])
            message = draw_fig5(
                world, runs["becca"][0], args.figures / names["fig5"], LABELS[config]
            )
        if message:
            print(message)
        results[config] = config_result(config, runs, args.steps)
        (args.figures / names["json"]).write_text(json.dumps(results[config], indent=1) + "\n")
        print(f"wrote {names['fig4']}, {names['fig5']} and {names['json']} in {args.figures}")
    print(f"all runs done in {time.perf_counter() - start:.0f} s")
    for config in CONFIGS:  # the half not run now, as it was last measured
        stored = args.figures / figure_names(config)["json"]
        if config not in results and stored.exists():
            kept = json.loads(stored.read_text())
            if kept.get("steps") == args.steps:
                results[config] = kept
                print(f"{config}: numbers from {stored} ({kept['date']}, commit {kept['commit']})")
    draw_stages(results, args.figures / "fig_stages.png")
    markdown, _ = summarize(results)
    print(markdown)
    if not args.no_doc:
        benchdoc.update_section("paper", markdown)
        print(f"wrote section 'paper' of {benchdoc.DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
