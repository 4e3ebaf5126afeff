"""Benchmark the embodied and adapter worlds: reach, arm_camera, dmc:reacher-easy, gym:CartPole-v1.

BECCA (default and paper presets), random, tabular Q-learning and the expert where the
world has one, over seeds in parallel; writes docs/benchmarks.md section "embodied" and
docs/figures/bench_embodied.png.

    python scripts/bench_embodied.py [--seeds 3] [--steps 20000] [--jobs 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from testbed import bench

WORLDS = ("reach", "arm_camera", "dmc:reacher-easy", "gym:CartPole-v1")
# World options per world; none are needed: gym:CartPole-v1's default reward mapping
# (worlds.gym_adapter.REWARD_DEFAULTS) is 0 per step alive and -1 for falling.
OPTIONS: dict = {}
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "bench_embodied.png"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args()
    agents = ("becca", "becca-paper", "random", "qlearning", "expert")
    result = bench.run_bench(
        WORLDS,
        agents,
        range(args.seeds),
        args.steps,
        jobs=args.jobs,
        progress=True,
        options=OPTIONS,
    )
    result["meta"]["command"] = (
        f"python scripts/bench_embodied.py --seeds {args.seeds} --steps {args.steps}"
    )
    print(bench.table_markdown(result["cells"]))
    bench.write_doc(result, section="embodied", figure=FIGURE)


if __name__ == "__main__":
    main()
