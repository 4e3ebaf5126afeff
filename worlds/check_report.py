"""The world checker's report (:class:`CheckReport`, its :class:`Problem` entries) and the
collector the checks add problems to (:class:`Rules`), which keeps one of each kind of repeated
failure with a count."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

# Numbers in a message, so that failures differing only in them count as one kind.
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf")


@dataclass(frozen=True)
class Problem:
    """One broken rule: ``check`` names the rule (see the module docstring), ``message`` says what happened."""

    check: str
    message: str

    def __str__(self) -> str:
        return self.message


@dataclass
class CheckReport:
    """What :func:`check` found: ``problems`` (empty when the world keeps every rule), ``notes`` (worth knowing,
    not wrong) and ``measured`` (ms per step, rewards per step)."""

    world: str
    steps: int
    seed: int
    problems: list[Problem] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    measured: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems

    def checks_failed(self) -> set[str]:
        """The names of the rules broken."""
        return {problem.check for problem in self.problems}

    def format(self) -> str:
        """The report as text, one problem or note a line."""
        lines = [f"world {self.world!r}: {self.steps} steps of random actions, seed {self.seed}"]
        m = self.measured
        if "median_ms" in m:
            lines.append(
                f"  step cost      {m['median_ms']:.3f} ms median wall-clock, {m['cpu_ms']:.3f} ms CPU (bar {m['bar_ms']:g} ms)"
            )
        if "reward_min" in m:
            lines.append(
                f"  reward         {m['reward_min']:+.3f} to {m['reward_max']:+.3f}, random actions {m['random_mean']:+.4f} per step"
            )
        if "expert_mean" in m:
            lines.append(f"  expert         {m['expert_mean']:+.4f} per step")
        lines += [f"  note: {note}" for note in self.notes]
        lines += [f"  PROBLEM ({problem.check}): {problem.message}" for problem in self.problems]
        lines.append(
            "  OK: no problems found"
            if self.ok
            else f"  {len(self.problems)} problem{'s' * (len(self.problems) != 1)} found"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


class Rules:
    """Collects problems; of a failure that repeats (the same message but for its numbers) only the first is kept, with a count."""

    def __init__(self, report: CheckReport) -> None:
        self.report = report
        self._first: dict[tuple[str, str], int] = {}
        self._count: dict[tuple[str, str], int] = {}

    def add(self, check: str, message: str, *, group: bool = False) -> None:
        if group:
            key = (check, _NUMBER.sub("#", message))
            self._count[key] = self._count.get(key, 0) + 1
            if key in self._first:
                return
            self._first[key] = len(self.report.problems)
        self.report.problems.append(Problem(check, message))

    def finish(self) -> None:
        """Add the repeat counts to the problems they belong to."""
        for key, index in self._first.items():
            if self._count[key] > 1:
                problem = self.report.problems[index]
                self.report.problems[index] = Problem(
                    problem.check, f"{problem.message} (and {self._count[key] - 1} more like it)"
                )
