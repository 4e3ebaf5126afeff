"""What a long run tells the person who started it: progress, and a reward that never changes.

Progress goes to stderr. On a terminal it is a tqdm bar; when stderr is a file or a pipe
(a log of a batch job), a bar's carriage-return redraws pile up in the file, so it is
instead one line every :data:`EVERY_SECONDS` and one at the end (:class:`StepLines` for
the steps of one run, :class:`CountLines` for the cells of a benchmark or a sweep,
:func:`cell_progress` picks); ``--quiet`` shows neither.

A reward that has not changed over a run's first :data:`FLAT_STEPS` steps carries nothing to
learn from: a goal that random actions never reach (``dmc:finger-spin``), or a mapping that
loses the signal. :func:`flat_reward` finds it, :class:`FlatRewardWatch` reports it during a
run as soon as it is known, and :func:`flat_reward_lines` in a benchmark's or sweep's summary.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TextIO

import numpy as np

from becca.runner import Callback, ProgressLines

__all__ = [
    "EVERY_SECONDS",
    "FLAT_STEPS",
    "CountLines",
    "FlatRewardWatch",
    "StepLines",
    "cell_progress",
    "flat_reward",
    "flat_reward_lines",
    "flat_reward_warning",
    "is_terminal",
]

EVERY_SECONDS = 10.0
"""Seconds between progress lines when stderr is not a terminal."""
FLAT_STEPS = 2000
"""Steps over which an unchanging reward is reported."""
FLAT_TOLERANCE = 1e-9
"""Rewards that differ by at most this much count as the same (dmc point_mass pays 1e-230)."""


def is_terminal(stream: TextIO | None = None) -> bool:
    """Whether ``stream`` (default stderr) is a terminal; False for files, pipes and closed streams."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _write(line: str) -> None:
    """One line to stderr, above a tqdm bar if one is drawn there."""
    try:
        from tqdm import tqdm
    except ImportError:
        print(line, file=sys.stderr, flush=True)
    else:
        tqdm.write(line, file=sys.stderr)


StepLines = ProgressLines
"""A :class:`becca.Callback` printing one progress line every ``every`` seconds and one at the
end (:class:`becca.runner.ProgressLines`, which ``becca.run(progress="lines")`` uses too)."""


class CountLines:
    """Cells done of a total, one line every ``every`` seconds and one at the end, with the API of the
    tqdm bar it stands in for (``update``, ``set_postfix_str``, ``write``, ``close``)."""

    def __init__(
        self,
        total: int,
        desc: str,
        every: float = EVERY_SECONDS,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total, self.desc, self.every, self.stream, self.clock = (
            total,
            desc,
            every,
            stream,
            clock,
        )
        self.n, self.note = 0, ""
        self.started = self.last = clock()
        self.closed = False

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.clock() - self.last >= self.every:
            self._line()

    def set_postfix_str(self, note: str) -> None:
        self.note = note

    def write(self, text: str, file: TextIO | None = None) -> None:
        print(text, file=file or self.stream or sys.stderr, flush=True)

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._line()

    def _line(self) -> None:
        now = self.last = self.clock()
        share = f" ({100 * self.n / self.total:.0f}%)" if self.total else ""
        note = f"; last {self.note}" if self.note else ""
        line = (
            f"{self.desc}: {self.n} of {self.total} cells{share}, {now - self.started:.0f} s{note}"
        )
        print(line, file=self.stream or sys.stderr, flush=True)


def cell_progress(total: int, desc: str):
    """A tqdm bar of ``total`` cells on stderr when it is a terminal, else :class:`CountLines`."""
    if not is_terminal():
        return CountLines(total, desc)
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="cell", dynamic_ncols=True, file=sys.stderr)


def flat_reward(rewards: Sequence[float], steps: int = FLAT_STEPS) -> float | None:
    """The reward of a run whose first ``steps`` rewards are all the same (within
    :data:`FLAT_TOLERANCE`); None when they change, or the run is shorter than ``steps``."""
    first = np.asarray(rewards, dtype=np.float64)[:steps]
    if first.shape[0] < steps or not np.isfinite(first).all():
        return None
    return float(first[0]) if float(np.ptp(first)) <= FLAT_TOLERANCE else None


def flat_reward_warning(what: str, value: float, steps: int = FLAT_STEPS) -> str:
    """The one-line warning for ``what`` (a world, or world and agent) whose reward stayed ``value``."""
    shown = "0" if abs(value) < 1e-6 else f"{value:+.4g}"
    return (
        f"warning: {what}: the reward was {shown} on each of the first {steps:,} steps, "
        "so there is nothing to learn from it yet (a goal these actions never reach, or a "
        "reward mapping that loses the signal: see docs/ecosystem.md)"
    )


class FlatRewardWatch(Callback):
    """A :class:`becca.Callback` that reports, once, a reward unchanged over the first
    :data:`FLAT_STEPS` steps, as soon as the run reaches them: ``report(line)`` (default: stderr,
    above a progress bar). ``value`` is the reward it stayed at, or None."""

    def __init__(
        self, report: Callable[[str], None] | None = None, steps: int = FLAT_STEPS
    ) -> None:
        self.report, self.steps = report or (lambda line: _write(f"becca: {line}")), steps
        self.value: float | None = None

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self.name, self.first, self.value = world.name, [], None

    def on_step(self, step, agent, world) -> None:
        if len(self.first) < self.steps:
            self.first.append(step.reward)
            if len(self.first) == self.steps:
                self.value = flat_reward(self.first, self.steps)
                if self.value is not None:
                    self.report(flat_reward_warning(self.name, self.value, self.steps))


def _seeds(seeds: Iterable[int]) -> str:
    seeds = sorted(set(seeds))
    return ("seed " if len(seeds) == 1 else "seeds ") + ", ".join(map(str, seeds))


def flat_reward_lines(rows: Iterable[dict[str, Any]]) -> list[str]:
    """Warnings for a benchmark's cells or a sweep's rows (dicts with ``world``, ``agent``,
    ``seed`` and ``flat_reward``): one line per world and agent whose reward stayed flat."""
    groups: dict[tuple[str, str, float], list[int]] = {}
    for row in rows:
        value = row.get("flat_reward")
        if value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        groups.setdefault((row["world"], row["agent"], float(value)), []).append(int(row["seed"]))
    return [
        flat_reward_warning(f"{world} ({agent}, {_seeds(seeds)})", value)
        for (world, agent, value), seeds in groups.items()
    ]
