"""A one-page report of a recorded run (a BECCA log, :mod:`testbed.logs`): a matplotlib Figure
(:func:`report_figure`, for a notebook or any format the caller saves it in), or a PNG
(:func:`write_report`, what ``becca report`` writes).

Left column, against the step: the reward and its moving average; the world's
numeric state (gaze, joint angles, ...) with the rewarded band shaded where the
world defines one; the size of the agent's model (groups, features, model pairs).
Right column: the learned features as small images, when the observation starts
with pixels (the log has a pixel view) and the log holds a snapshot of a BECCA
agent; and a summary of the run.

The rewarded band comes from the log's metadata (``world.reward_band`` or the
world option ``reward_band``): a dict ``{state key: [low, high]}``; one pair
``[low, high]``, drawn on the first state key containing ``gaze`` (else the first
numeric key); or a list of pairs, drawn on the ``gaze`` keys in order.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from testbed.logs import Episode, load_snapshot, no_steps_error, read
from testbed.scratch import scratch_dir

__all__ = ["feature_images", "moving_average", "report_figure", "write_report"]

MAX_STATE_LINES = 6


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Means of ``values`` over each run of ``window`` consecutive elements: shape (len - window + 1,)."""
    values = np.asarray(values, dtype=np.float64)
    if window < 1:
        raise ValueError(f"moving_average: window must be >= 1, got {window}")
    if values.size < window:
        return np.empty(0)
    total = np.concatenate([[0.0], np.cumsum(values)])
    return (total[window:] - total[:-window]) / window


def _numeric_state(episode: Episode) -> dict[str, np.ndarray]:
    """Plottable state series: numeric scalars, and the elements of short numeric arrays as ``key[i]``."""
    series: dict[str, np.ndarray] = {}
    kinds = {f["key"]: f["kind"] for f in episode.metadata["state_fields"]}
    for key, values in episode.states.items():
        if kinds[key] in ("double", "int"):
            series[key] = np.asarray(values, dtype=np.float64)
        elif kinds[key] == "doubles" and isinstance(values, np.ndarray) and values.ndim >= 1:
            flat = values.reshape(len(values), -1)
            if flat.shape[1] <= 4:
                for i in range(flat.shape[1]):
                    series[f"{key}[{i}]"] = flat[:, i]
    return dict(list(series.items())[:MAX_STATE_LINES])


def _bands(band: Any, keys: list[str]) -> dict[str, tuple[float, float]]:
    """The rewarded band per state key (see the module docstring)."""
    if band is None or not keys:
        return {}
    if isinstance(band, dict):
        return {k: (float(v[0]), float(v[1])) for k, v in band.items() if k in keys}
    band = np.asarray(band, dtype=np.float64)
    gaze = [k for k in keys if "gaze" in k] or keys
    if band.shape == (2,):
        return {gaze[0]: (band[0], band[1])}
    if band.ndim == 2 and band.shape[1] == 2:
        return {k: (b[0], b[1]) for k, b in zip(gaze, band)}
    return {}


def snapshot_agent(episode: Episode, log_path: str | Path):
    """The BECCA agent of the log's last snapshot, or (None, why not)."""
    meta = episode.metadata
    if not episode.snapshots:
        return None, "the log holds no agent snapshot"
    if not str(meta.get("agent_class", "")).startswith("becca.agent."):
        return None, f"agent {meta.get('agent_class')} is not BECCA"
    import becca

    name = episode.snapshots[-1].name
    with scratch_dir("report") as tmp:
        file = load_snapshot(log_path, out=Path(tmp) / "agent")
        try:
            return becca.Agent.load(file), None
        except ValueError as error:  # named after the log and its attachment, not the copy
            message = str(error).replace(str(file), f"{log_path}: agent snapshot {name!r}")
            raise ValueError(message) from None


def relevance_panel(fig: Figure, cell, episode: Episode, log_path: str | Path) -> None:
    """Draw in ``cell`` how much each observation element counts in the agent's contexts
    (:meth:`becca.Agent.relevance`, from the last snapshot): for a pixel view, the weight of
    each pixel (the larger of a pixel's and its complement's), else one bar per element."""
    agent, reason = snapshot_agent(episode, log_path)
    ax = fig.add_subplot(cell)
    if agent is None:
        ax.axis("off")
        ax.text(0.5, 0.5, f"no relevance: {reason}", ha="center", va="center", fontsize=9)
        return
    relevance = agent.relevance()
    weights = relevance["observation"]
    view = episode.metadata.get("view")
    counted = int((relevance["features"] > 0).sum())
    title = (
        f"relevance, 0 to 1: {int((weights > 0).sum())}/{weights.size}\n"
        f"observations, {counted}/{relevance['features'].size} features"
    )
    if view is not None and weights.size >= int(view["height"]) * int(view["width"]):
        h, w = int(view["height"]), int(view["width"])
        image = weights[: h * w]
        if weights.size >= 2 * h * w:
            image = np.maximum(image, weights[h * w : 2 * h * w])
        shown = ax.imshow(
            image.reshape(h, w), cmap="viridis", vmin=0, vmax=1, interpolation="nearest"
        )
        fig.colorbar(shown, ax=ax, fraction=0.08, shrink=0.8)
        ax.set_xticks([])
        ax.set_yticks([])
    else:
        ax.bar(np.arange(weights.size), weights, color="C2", width=1.0)
        ax.set_ylim(0, 1.05)
        ax.set_xlabel("observation element", fontsize=8)
        ax.tick_params(labelsize=7)
    ax.set_title(title, fontsize=8, loc="left")


def feature_images(
    episode: Episode, log_path: str | Path
) -> tuple[list[tuple[int, np.ndarray]], str | None]:
    """The learned features as (index, (h, w) image) pairs, from the log's last agent snapshot.

    Each image is the feature's weight on each pixel; where the observation is
    pixels followed by their complements (checked on the recorded observations),
    the weight on a pixel minus the weight on its complement, so bright means "this
    pixel light" and dark "this pixel dark". Features built on lower features are
    projected through them. Returns ([], reason) when there is nothing to show.
    """
    meta = episode.metadata
    view = meta.get("view")
    if view is None:
        return [], "the observation is not pixels"
    agent, reason = snapshot_agent(episode, log_path)
    if agent is None:
        return [], reason
    vectors = agent.feature_vectors()
    if not vectors:
        return [], "the agent had made no features"
    h, w = int(view["height"]), int(view["width"])
    p = h * w
    n_obs, n_act = int(meta["n_observations"]), int(meta["n_actions"])
    obs = episode.observations
    complements = (
        n_obs >= 2 * p and len(obs) > 0 and np.allclose(obs[:, :p] + obs[:, p : 2 * p], 1.0)
    )
    offset = n_obs + n_act  # lower features follow the observation and the previous action
    images: list[np.ndarray] = []
    for index, vector in enumerate(vectors):
        vector = np.asarray(vector, dtype=np.float64)
        image = vector[:p] - vector[p : 2 * p] if complements else vector[:p].copy()
        for j in np.flatnonzero(vector[offset:]):
            if j < index:
                image = image + vector[offset + j] * images[j]
        images.append(image)
    return [(i, image.reshape(h, w)) for i, image in enumerate(images)], None


def report_title(episode) -> str:
    """The report's title: world, the run's seed as the user gave it (or as ``becca run`` drew it), steps."""
    meta = episode.metadata
    # The run seed, not the world's seed derived from it.
    seed = meta.get("run_seed", meta["world_seed"])
    cut = "" if episode.complete else ", log cut off"
    return f"{meta['world']}  (seed {seed}, {len(episode)} steps{cut})"


def report_figure(
    log_path: str | Path, *, window: int | None = None, max_features: int = 36
) -> Figure:
    """The report of the log at ``log_path`` as a matplotlib Figure (13 x 8.5 in at 100 dpi).

    ``window`` is the moving-average window in steps (default: a twentieth of the
    run, 1 to 1000); ``max_features`` caps the feature images drawn (1 to 400). The
    page has six panels, each drawn by its own function: reward, world state and
    agent model down the left; learned features, relevance and a summary on the right.
    The figure is not registered with pyplot (no window, nothing kept open): a notebook
    shows it as a cell's value, and ``fig.savefig(path)`` writes it in any format.
    """
    if window is not None and (not isinstance(window, (int, np.integer)) or window < 1):
        raise ValueError(f"report: window must be an integer >= 1 (steps), got {window!r}")
    if not isinstance(max_features, (int, np.integer)) or not 1 <= max_features <= 400:
        raise ValueError(
            f"report: max_features must be an integer in [1, 400], got {max_features!r}"
        )
    episode = read(log_path)
    if not len(episode):
        raise no_steps_error(log_path)
    T = len(episode)
    window = window or int(np.clip(T // 20, 1, 1000))

    fig = Figure(figsize=(13, 8.5), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3, 3, width_ratios=[2.3, 0.5, 0.5])
    ax_reward = fig.add_subplot(grid[0, 0])
    ax_state = fig.add_subplot(grid[1, 0], sharex=ax_reward)
    ax_agent = fig.add_subplot(grid[2, 0], sharex=ax_reward)
    fig.suptitle(report_title(episode), fontsize=13)

    _reward_panel(ax_reward, episode, window)
    _state_panel(ax_state, episode)
    _agent_panel(ax_agent, episode)
    _features_panel(fig, grid[0:2, 1:3], episode, log_path, max_features)
    relevance_panel(fig, grid[2, 1], episode, log_path)
    _summary_panel(fig.add_subplot(grid[2, 2]), episode)
    return fig


def write_report(
    log_path: str | Path, out_png: str | Path, *, window: int | None = None, max_features: int = 36
) -> Path:
    """Write :func:`report_figure` of the log at ``log_path`` to the PNG ``out_png`` (overwritten;
    its directory is created) and return its path."""
    fig = report_figure(log_path, window=window, max_features=max_features)
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    return out


def _message(ax, text: str) -> None:
    """``text`` in the middle of ``ax``, for a panel with nothing to plot."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)


def _reward_panel(ax, episode: Episode, window: int) -> None:
    """The reward per step (runs up to 1,000 steps) and its moving average over ``window`` steps."""
    steps, T = episode.steps + 1, len(episode)
    if T:
        if T <= 1000:  # longer runs show only the average: the raw trace would be a solid block
            ax.plot(steps, episode.rewards, color="0.75", lw=0.5, label="reward")
        average = moving_average(episode.rewards, window)
        ax.plot(
            steps[window - 1 :],
            average,
            color="C0",
            lw=1.8,
            label=f"moving average ({window} steps)",
        )
        ax.legend(loc="lower right", fontsize=8)
    ax.set_ylabel("reward")
    ax.set_title("reward", fontsize=10, loc="left")


def _state_panel(ax, episode: Episode) -> None:
    """The world's numeric state over the run, with the rewarded band of each key that has one."""
    steps = episode.steps + 1
    series = _numeric_state(episode)
    bands = _bands(episode.metadata.get("reward_band"), list(series))
    for n, (key, values) in enumerate(series.items()):
        color = f"C{n}"
        ax.plot(steps, values, color=color, lw=0.7, label=key)
        if key in bands:
            low, high = bands[key]
            ax.axhspan(low, high, color=color, alpha=0.15, lw=0, label=f"rewarded band ({key})")
    if series:
        ax.legend(loc="upper right", fontsize=8, ncol=2)
    else:
        _message(ax, "the world records no numeric state")
    ax.set_title("world state", fontsize=10, loc="left")


def _agent_panel(ax, episode: Episode) -> None:
    """The agent's model over the run: features and groups, and model pairs on a second axis."""
    steps, agent = episode.steps + 1, episode.agent
    if len(episode) and agent["n_features"].any():
        ax.plot(steps, agent["n_features"], color="C0", label="features")
        ax.plot(steps, agent["n_groups"], color="C1", label="groups")
        ax.set_ylabel("features, groups")
        pairs = ax.twinx()
        pairs.plot(steps, agent["n_pairs"], color="C2", lw=1, label="model pairs")
        pairs.set_ylabel("model pairs", color="C2")
        ax.legend(loc="upper left", fontsize=8)
    else:
        _message(ax, "the agent reports no features")
    ax.set_title("agent model", fontsize=10, loc="left")
    ax.set_xlabel("step")


def _features_panel(fig, cell, episode: Episode, log_path, max_features: int) -> None:
    """The learned features as images (:func:`feature_images`), most attended first, in the grid ``cell``."""
    features, reason = feature_images(episode, log_path)
    if not features:
        ax = fig.add_subplot(cell)
        ax.axis("off")
        ax.text(0.5, 0.5, f"no feature images:\n{reason}", ha="center", va="center", fontsize=9)
        return
    attended = episode.agent["attended_feature"]
    share = np.bincount(attended[attended >= 0], minlength=len(features)) / max(len(episode), 1)
    order = sorted(range(len(features)), key=lambda i: (-share[i], i))  # most attended first
    shown = [features[i] for i in order[:max_features]]
    cols = math.ceil(math.sqrt(len(shown)))
    rows = math.ceil(len(shown) / cols)
    sub = cell.subgridspec(rows + 1, cols, height_ratios=[0.25] + [1] * rows)
    head = fig.add_subplot(sub[0, :])
    head.axis("off")
    head.set_title(
        f"learned features: {len(shown)} of {len(features)}, most attended first\n(index: % of steps attended)",
        fontsize=10,
    )
    for k, (index, image) in enumerate(shown):
        ax = fig.add_subplot(sub[1 + k // cols, k % cols])
        scale = float(np.abs(image).max()) or 1.0
        ax.imshow(image, cmap="gray", vmin=-scale, vmax=scale, interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{index}: {100 * share[index]:.0f}%", fontsize=7, pad=2)


def _summary_panel(ax, episode: Episode) -> None:
    """The run in a few lines of text: world, agent, steps, how it ended, rewards, final model."""
    meta, agent, T = episode.metadata, episode.agent, len(episode)
    ax.axis("off")
    lines = [
        f"world      {meta['world']}",
        f"agent      {str(meta.get('agent_class', '?')).rsplit('.', 1)[-1]}",
        f"steps      {T} of {meta.get('steps_requested')}",
        f"ended      {_ending(episode)}",
    ]
    if T:
        half = episode.rewards[T // 2 :]
        lines += [
            f"mean reward     {episode.rewards.mean():+.3f}",
            f"last-half mean  {half.mean():+.3f}",
        ]
        if agent["n_features"].any():
            lines.append(
                f"final model     {agent['n_groups'][-1]} groups, {agent['n_features'][-1]} features, {agent['n_pairs'][-1]} pairs"
            )
    lines.append(f"time base  {meta.get('time_base')}")
    ax.text(
        0.0,
        1.0,
        "\n".join(lines),
        ha="left",
        va="top",
        family="monospace",
        fontsize=8.5,
        transform=ax.transAxes,
    )


def _ending(episode: Episode) -> str:
    if episode.end is None:
        return "killed (no end record)"
    if episode.end.get("error"):
        return f"error: {episode.end['error']}"[:60]
    return "interrupted (Ctrl-C)" if episode.end.get("interrupted") else "normally"
