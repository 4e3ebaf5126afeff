"""Benchmark the BECCA agent alone: microseconds per step and peak memory.

Streams like the paper's mural task: a gaze moves over a 1D image of black bars
on white, driven by the agent's own actions (8: four step sizes each way); the
observation is the pixelized view and its complement. "Inputs" counts what the
agent senses: observation plus its 8 previous-action elements (58 for the mural).

    python scripts/bench_agent.py            # full run, writes docs/benchmarks.md section "agent"
    python scripts/bench_agent.py --quick    # fewer steps, prints only
    python scripts/bench_agent.py --against e262de6   # this agent and that commit's, in turns
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from worlds.encoders import StepActions, with_complements  # noqa: E402

N_ACTIONS = 8
STEPS = StepActions((1 / 2, 1 / 4, 1 / 8, 1 / 16)).table[:, 0]


class MuralStream:
    """A gaze over a bar image; ``n_pixels`` pixels in view, observation = pixels ++ complements."""

    def __init__(self, n_observations: int, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        self.n_pixels = n_observations // 2
        width = 4 * self.n_pixels
        image = np.ones(width)
        for _ in range(3):
            start = self.rng.integers(0, width - width // 10)
            image[start : start + self.rng.integers(width // 20, width // 8)] = 0.0
        self.image = image
        self.half = self.n_pixels  # view is half the image wide, pixels average 2 image cells
        self.gaze = float(width / 2)

    def observe(self) -> np.ndarray:
        start = int(np.clip(self.gaze - self.half, 0, self.image.size - 2 * self.half))
        view = self.image[start : start + 2 * self.half].reshape(self.n_pixels, 2).mean(axis=1)
        return with_complements(view)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        self.gaze = float(
            np.clip(
                self.gaze + (action @ STEPS) * self.half, self.half, self.image.size - self.half
            )
        )
        if self.rng.random() < 0.1:
            self.gaze = float(self.rng.uniform(self.half, self.image.size - self.half))
        reward = 1.0 if abs(self.gaze - self.image.size / 2) < self.image.size / 16 else 0.0
        return self.observe(), reward


def measure(inputs: int, warmup: int, timed: int, preset: str) -> dict:
    """Median us per step over ``timed`` steps after ``warmup`` steps, and peak RSS."""
    import becca
    from becca.runner import single_threaded_blas

    single_threaded_blas().__enter__()  # for the whole measuring process, as becca.run does
    config = becca.Config.paper() if preset == "paper" else becca.Config()
    n_obs = inputs - N_ACTIONS
    stream = MuralStream(n_obs)
    agent = becca.Agent(n_obs, N_ACTIONS, config=config, seed=0)
    observation, reward = stream.observe(), 0.0
    times = np.zeros(timed)
    for t in range(warmup + timed):
        start = time.perf_counter()
        action = agent.step(observation, reward)
        if t >= warmup:
            times[t - warmup] = time.perf_counter() - start
        observation, reward = stream.step(action)
    return {
        "inputs": inputs,
        "preset": preset,
        "steps": warmup + timed,
        "median_us": float(np.median(times) * 1e6),
        "p90_us": float(np.percentile(times, 90) * 1e6),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        **agent.summary(),
    }


WORLDS = ("mural_2d", "arm_camera")
# Four times the 50,000 steps of the target, so that a cost that stops growing shows as such.
WORLD_STEPS = 200_000
BLOCK = 20_000


def measure_world(world_name: str, steps: int, seed: int = 0) -> dict:
    """The agent's own step time in a real world over a long run: the median of each block of
    ``BLOCK`` steps (a flat cost as the model fills shows as equal medians) and of the last
    2,000 steps, with the model's size at the end."""
    import becca
    import worlds

    world = worlds.make(world_name)
    try:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=seed)
        result = becca.run(agent, world, steps, seed=seed)
    finally:
        world.close()
    seconds = np.asarray(result.agent_seconds)
    blocks = [float(np.median(seconds[i : i + BLOCK]) * 1e6) for i in range(0, seconds.size, BLOCK)]
    return {
        "world": world_name,
        "steps": int(result.steps),
        "last_2000_median_us": float(np.median(seconds[-2000:]) * 1e6),
        "block_median_us": blocks,
        "last_half_reward": float(result.last_half_mean),
        **agent.summary(),
    }


AGAINST = "e262de6"  # the agent of 2026-12-15, the cost the general learner is held to (1.2x)
TURN = 250  # steps each agent takes in its turn


def load_becca_at(commit: str, into: Path):
    """The package ``becca`` as it was at ``commit`` (``git archive``), imported as
    ``becca_at_<commit>`` beside today's ``becca``."""
    import importlib.util
    import io
    import tarfile

    root = Path(__file__).resolve().parent.parent
    tar = subprocess.run(
        ["git", "-C", str(root), "archive", commit, "becca"], capture_output=True, check=True
    ).stdout
    tarfile.open(fileobj=io.BytesIO(tar)).extractall(into, filter="data")
    name = f"becca_at_{commit}"
    spec = importlib.util.spec_from_file_location(
        name, into / "becca" / "__init__.py", submodule_search_locations=[str(into / "becca")]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def side_by_side(commit: str, inputs: int = 58, warmup: int = 10_000, timed: int = 4_000) -> dict:
    """Median us per step of today's default agent and of ``commit``'s, each on its own
    mural-like stream from the same seed, stepped in turns of ``TURN`` steps in one process, so
    that the machine's load falls on both alike."""
    import tempfile

    import becca
    from becca.runner import single_threaded_blas

    single_threaded_blas().__enter__()
    n_obs = inputs - N_ACTIONS
    with tempfile.TemporaryDirectory() as folder:
        then = load_becca_at(commit, Path(folder))
        agents = {
            "now": becca.Agent(n_obs, N_ACTIONS, seed=0),
            commit: then.Agent(n_obs, N_ACTIONS, seed=0),
        }
    streams = {key: MuralStream(n_obs) for key in agents}
    state = {key: (streams[key].observe(), 0.0) for key in agents}
    times = {key: [] for key in agents}
    total = warmup + timed
    for start in range(0, total, TURN):
        for key, agent in agents.items():
            observation, reward = state[key]
            for t in range(start, min(start + TURN, total)):
                begin = time.perf_counter()
                action = agent.step(observation, reward)
                if t >= warmup:
                    times[key].append(time.perf_counter() - begin)
                observation, reward = streams[key].step(action)
            state[key] = (observation, reward)
    now, old = (float(np.median(times[key]) * 1e6) for key in agents)
    return {"inputs": inputs, "commit": commit, "now_us": now, "then_us": old, "ratio": now / old}


def in_subprocess(inputs: int, warmup: int, timed: int, preset: str) -> dict:
    """Each measurement in a fresh process, so peak memory is its own."""
    return _call(f"measure({inputs}, {warmup}, {timed}, {preset!r})")


def _call(expression: str) -> dict:
    """``bench_agent.<expression>`` evaluated in a fresh Python process; its JSON result."""
    code = f"import bench_agent, json; print(json.dumps(bench_agent.{expression}))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=Path(__file__).parent,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="1,000 warm-up steps, no long-run memory test, no doc"
    )
    parser.add_argument(
        "--targets-only",
        action="store_true",
        help="only the rows with a target: 58 inputs, memory, and the real worlds",
    )
    parser.add_argument(
        "--against",
        metavar="COMMIT",
        help=f"only this agent beside COMMIT's on one stream, in turns (the target's {AGAINST})",
    )
    args = parser.parse_args()
    if args.against:
        print(json.dumps(_call(f"side_by_side({args.against!r})")), flush=True)
        return
    warmup, timed = (1000, 500) if args.quick else (10_000, 2_000)
    rows = []
    for preset in ("default", "paper"):
        for inputs in (58,) if args.targets_only else (58, 50, 200, 1000, 2000):
            row = in_subprocess(inputs, warmup, timed, preset)
            rows.append(row)
            print(json.dumps(row), flush=True)
    memory = None if args.quick else in_subprocess(58, 100_000, 1, "default")
    pair = None if args.quick else _call(f"side_by_side({AGAINST!r})")
    if pair:
        print(json.dumps(pair), flush=True)
    world_rows = []
    for name in WORLDS:
        steps = 5_000 if args.quick else WORLD_STEPS
        world_rows.append(_call(f"measure_world({name!r}, {steps})"))
        print(json.dumps(world_rows[-1]), flush=True)
    if memory:
        print(json.dumps(memory), flush=True)
    if args.quick:
        return
    targets = {58: 300, 2000: 20_000}
    lines = [
        "## The agent alone (`scripts/bench_agent.py`)",
        "",
        "Median microseconds per `Agent.step` at steady state: timed over 2,000 steps after 10,000 warm-up",
        "steps, on a mural-like stream (a gaze over a bar image driven by the agent's own 8 actions;",
        "observation = pixels and complements; inputs = observation + 8 previous-action elements).",
        "Each row runs in its own process.",
        "",
        "| inputs | config | median us/step | p90 us/step | groups | features | pairs | target | met |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        target = targets.get(r["inputs"])
        met = "" if target is None else ("yes" if r["median_us"] <= target else "**no**")
        lines.append(
            f"| {r['inputs']} | {r['preset']} | {r['median_us']:.0f} | {r['p90_us']:.0f} | {r['groups']} | {r['features']} | {r['pairs']} | "
            f"{'' if target is None else f'<= {target:,} us'} | {met} |"
        )
    lines += [
        "",
        f"Peak memory (resident set, whole Python process) after 100,000 steps at 58 inputs, default config: "
        f"**{memory['peak_rss_mb']:.0f} MB** (target <= 1 GB; {memory['groups']} groups, {memory['features']} features, {memory['pairs']} pairs).",
        f"Side by side with the agent of {AGAINST} (2026-12-15) on one stream, in turns of {TURN} steps in one "
        f"process, 58 inputs: **{pair['now_us']:.0f} us** against {pair['then_us']:.0f} us, "
        f"**{pair['ratio']:.2f}x** (target <= 1.2x and <= 100 us).",
        "For comparison, BECCA 10, the last public release (brohrer/becca), needs 2,600 us per step on grid_1D "
        '(docs/paper.md, "Sources").',
        "",
        f"In real worlds, default config, seed 0, {WORLD_STEPS:,} steps: the agent's own time per step (the world's",
        f"rendering and physics not included), median of each block of {BLOCK:,} steps and of the last 2,000 (target",
        "<= 1,000 us, and flat as the model fills); *growth*: the last block's median against the first's and",
        f"against the third's (steps {2 * BLOCK:,}-{3 * BLOCK:,}), in percent.",
        "",
        f"| world | median us/step per {BLOCK:,}-step block | growth from the first block, from the third | last 2,000 steps | target | met | pairs | features | last-half reward |",
        "|---|---|---|---:|---:|---|---:|---:|---:|",
    ]
    for r in world_rows:
        met = "yes" if r["last_2000_median_us"] <= 1000 else "**no**"
        b = r["block_median_us"]
        blocks = ", ".join(f"{x:.0f}" for x in b)
        growth = (
            f"{100 * (b[-1] / b[0] - 1):+.0f}%, {100 * (b[-1] / b[min(2, len(b) - 1)] - 1):+.0f}%"
        )
        lines.append(
            f"| {r['world']} | {blocks} | {growth} | {r['last_2000_median_us']:.0f} | <= 1,000 us | {met} | {r['pairs']} | {r['features']} | {r['last_half_reward']:.3f} |"
        )
    lines += [""]
    from testbed import benchdoc

    benchdoc.update_section("agent", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
