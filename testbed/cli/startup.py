"""Ctrl-C while ``becca`` starts (its imports take a few tenths of a second) ends it as any
other Ctrl-C does, with one line and exit status 130, not a Python traceback.

:func:`quiet_interrupts_while_starting` runs first thing when ``testbed.cli`` is imported by
the ``becca`` command (or ``python -m testbed.cli``), and :func:`started` hands SIGINT back
to Python's own handler once :func:`testbed.cli.main.main` runs, whose ``KeyboardInterrupt``
handling takes over from there. Imported as a library, ``testbed.cli`` changes nothing.
"""

from __future__ import annotations

import os
import signal
import sys

EXIT_INTERRUPTED = 130


def _interrupted(number, frame) -> None:
    try:
        os.write(2, b"becca: interrupted\n")
    finally:
        os._exit(EXIT_INTERRUPTED)


def _is_command() -> bool:
    """Whether this process is the ``becca`` command (the console script, or ``python -m
    testbed.cli``, whose ``sys.argv[0]`` is ``-m`` while the package is imported)."""
    first = sys.argv[0] if sys.argv else ""
    return os.path.basename(first).removesuffix(".exe") == "becca" or first == "-m"


def quiet_interrupts_while_starting() -> None:
    """In the ``becca`` command, make SIGINT exit at once with status 130 until :func:`started`."""
    if _is_command() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _interrupted)


def started() -> None:
    """Give SIGINT back to Python (``KeyboardInterrupt``), if :func:`quiet_interrupts_while_starting` took it."""
    if signal.getsignal(signal.SIGINT) is _interrupted:
        signal.signal(signal.SIGINT, signal.default_int_handler)
