"""``becca run``'s signals: the first SIGINT or SIGTERM ends the run at a step boundary; a
second is noted, not obeyed, whether it comes while that step ends or while the log is
finished and the agent saved; a third stops at once, after saying so (inside a step, nothing
is saved; during the save, the file that was there stays).

:class:`RunSignals` is the :class:`becca.runner.StepBoundary` of the whole command. Inside
:func:`becca.run` the loop's own boundary takes the signals and would stop at once on the
second; :meth:`RunSignals.callbacks` (the first and the last of the run's callbacks) hand
them back to :class:`RunSignals` from the run's start, and tell it when the agent's and the
world's part of the last step is over (from then on only the step's callbacks, the end of the
run and the save remain), which the messages say.
"""

from __future__ import annotations

import os
import signal
from typing import Any

from becca.runner import Callback, StepBoundary, run

from ..common import describe

_LOOP = run.__code__  # a signal that comes while this frame runs comes between two calls

ABANDON_AFTER = 3
"""The signal that abandons the final save and log (the first ends the run, the second is noted)."""


class RunSignals(StepBoundary):
    """A :class:`StepBoundary` that notes a second signal on stderr and obeys only the third,
    raising ``KeyboardInterrupt`` (a step that hangs can still be stopped; a save under way
    leaves the previous file as it was). :attr:`finishing` says whether the agent's and the
    world's part of the last step is over."""

    def __init__(self) -> None:
        super().__init__()
        self.finishing = False
        self.count = 0
        self.failures: list[str] = []
        """One line for each output that failed (a full disk): the run stopped at a step boundary."""
        self._loop: StepBoundary | None = None
        self._in_callbacks = False  # between the first and the last callback of a step

    def fail(self, message: str) -> bool:
        """Note that an output failed (``message`` names it) and end the run at the next step
        boundary, as a signal would; False when the loop holds no boundary to stop at."""
        self.failures.append(message)
        if self._loop is None:
            return False
        if self._loop.received is None:
            self._loop.received = "a failed output"
        return True

    def _hold(self, number: int, frame: Any) -> None:
        name = signal.Signals(number).name
        self.count += 1
        if self.received is None:
            self.received = name
            if self._loop is not None and self._loop.received is None:
                self._loop.received = name  # the loop stops at its next boundary
            if self._in_callbacks or (frame is not None and frame.f_code is _LOOP):
                self.finishing = True  # no agent or world step follows
            return
        if self.count >= ABANDON_AFTER:
            _say(
                f"becca: {name} again: abandoning the final save and log (files being written "
                "keep what they had)"
                if self.finishing
                else f"becca: {name} again: stopping inside the step (the agent is not saved)"
            )
            raise KeyboardInterrupt
        _say(
            f"becca: {name} noted: finishing the log and saving the agent first "
            "(a third signal abandons them)"
            if self.finishing
            else f"becca: {name} noted: the run ends after the step under way "
            "(a third signal stops it inside the step, and the agent is not saved)"
        )

    def callbacks(self) -> tuple[Callback, Callback]:
        """The callbacks to pass first and last to :func:`becca.run` (see the module docstring)."""
        return _First(self), _Last(self)

    def output(self, callback: Callback, what: str, path) -> Callback:
        """``callback`` (one that writes the output ``what`` to ``path``) such that an
        ``OSError`` from it (a full disk) stops the run at a step boundary instead of
        aborting it, and is reported naming ``what`` and ``path``."""
        return _Output(self, callback, what, path)


class _Output(Callback):
    def __init__(self, signals: RunSignals, callback: Callback, what: str, path) -> None:
        self.signals, self.callback, self.what, self.path = signals, callback, what, path
        self.failed = False

    def _failure(self, error: OSError, when: str) -> str:
        return f"{self.what} {str(self.path)!r}: {describe(error)} ({when})"

    def on_start(self, agent, world, observation, steps, seed) -> None:
        try:
            self.callback.on_start(agent, world, observation, steps, seed)
        except OSError as error:  # before the first step: nothing is lost by stopping here
            raise OSError(self._failure(error, "before the first step")) from None

    def on_step(self, step, agent, world) -> None:
        if self.failed:
            return
        try:
            self.callback.on_step(step, agent, world)
        except OSError as error:
            self.failed = True
            message = self._failure(
                error, f"after step {step.index + 1}; the run stopped there, the file unfinished"
            )
            if not self.signals.fail(message):
                raise OSError(message) from None

    def on_end(self, result, agent, world) -> None:
        if self.failed:
            getattr(self.callback, "abandon", lambda: None)()
            return
        try:
            self.callback.on_end(result, agent, world)
        except OSError as error:
            if not self.failed:
                self.failed = True
                self.signals.failures.append(
                    self._failure(error, "while finishing it; the file is unfinished")
                )


class _First(Callback):
    def __init__(self, signals: RunSignals) -> None:
        self.signals = signals

    def on_start(self, agent, world, observation, steps, seed) -> None:
        loop = getattr(signal.getsignal(signal.SIGINT), "__self__", None)
        if not isinstance(loop, StepBoundary) or loop is self.signals:
            return  # the loop holds no signals here (not the main thread, or handlers of our own)
        self.signals._loop = loop
        if self.signals.received is not None and loop.received is None:
            loop.received = self.signals.received
        for name in StepBoundary.SIGNALS:
            number = getattr(signal, name)
            if getattr(signal.getsignal(number), "__self__", None) is loop:
                signal.signal(number, self.signals._hold)  # the loop's exit puts back ours

    def on_step(self, step, agent, world) -> None:
        self.signals._in_callbacks = True
        if self.signals.received is not None:
            self.signals.finishing = True  # the loop stops after this step's callbacks

    def on_end(self, result, agent, world) -> None:
        self.signals.finishing = True


class _Last(Callback):
    def __init__(self, signals: RunSignals) -> None:
        self.signals = signals
        self.last = -1

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self.last = steps - 1

    def on_step(self, step, agent, world) -> None:
        self.signals._in_callbacks = False
        if self.signals.received is not None or step.index == self.last:
            self.signals.finishing = True


def _say(text: str) -> None:
    try:
        os.write(2, (text + "\n").encode())
    except OSError:
        pass
