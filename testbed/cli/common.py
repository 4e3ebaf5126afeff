"""What every command of the ``becca`` command line shares: the usage error and exit statuses,
command-line literals (``--option name=value``, ``--seed``), checks of output paths made before
a run starts, and SIGTERM handled as Ctrl-C."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

EXIT_FAILED = 1
"""An output failed while the command ran (a full disk); one line on stderr names it."""
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + 15


def world_names(prefix: str = "", **_: object) -> list[str]:
    """The registered world names starting with ``prefix``: shell completion of a WORLD argument
    (``becca run mu<TAB>``); prefixes such as ``gym:`` complete as themselves."""
    import worlds

    return sorted(entry.name for entry in worlds.entries() if entry.name.startswith(prefix))


def describe(error: OSError) -> str:
    """An ``OSError``'s reason without its number or file name: 'No space left on device'."""
    return error.strerror or str(error) or type(error).__name__


class UsageError(Exception):
    """A mistake on the command line: reported on one line, exit status 2."""


def seed_value(text: str) -> int:
    """An ``argparse`` type for ``--seed``: a non-negative integer (argparse names the option in the error)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return value


def parse_value(text: str) -> Any:
    """A command-line literal: ``true``/``false`` -> bool, ``3`` -> int, ``0.5``/``1e-3`` -> float,
    ``[1, 2]`` or ``{"a": 1}`` -> JSON, ``"quoted"`` -> str without the quotes, anything else -> str."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text and text[0] in "[{\"":
        try:
            return json.loads(text)
        except json.JSONDecodeError as error:
            raise UsageError(f"cannot parse {text!r} as JSON: {error.msg}") from None
    return text


def parse_options(pairs: Sequence[str]) -> dict[str, Any]:
    """``["size=5", "noise=0.1"]`` -> ``{"size": 5, "noise": 0.1}`` (values as :func:`parse_value`)."""
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise UsageError(
                f"bad --option {pair!r}: expected name=value, with name a Python identifier"
            )
        if key in options:
            raise UsageError(f"--option {key!r} given twice")
        options[key] = parse_value(value)
    return options


def writable(
    path: str | None, what: str, *, force: bool = True, suffixes: Sequence[str] = ()
) -> Path | None:
    """Check before a run that ``path`` can be written, so a long run is not lost at the end.

    The directory must exist and be writable, the path must be a regular file or absent
    (never a directory, device or FIFO), and end with one of ``suffixes`` when given.
    """
    if path is None:
        return None
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        found = f"{p.suffix!r}" if p.suffix else "no suffix"
        raise UsageError(
            f"{what} {path!r}: expected a name ending in {', '.join(suffixes)}, got {found}"
        )
    if not p.parent.is_dir():
        if p.parent.exists():
            raise UsageError(f"{what} {path!r}: {str(p.parent)!r} is a file, not a directory")
        raise UsageError(f"{what} {path!r}: directory {str(p.parent)!r} does not exist")
    if p.is_dir():
        raise UsageError(f"{what} {path!r} is a directory, expected a file name")
    if p.exists() and not p.is_file():
        raise UsageError(f"{what} {path!r} is not a regular file; only a regular file is replaced")
    if p.exists() and not force:
        raise UsageError(f"{what} {path!r} already exists; pass --force to overwrite it")
    try:  # the real test: create a file there (access() says yes to root on a read-only mount)
        tempfile.TemporaryFile(dir=p.parent).close()
    except OSError as error:
        raise UsageError(
            f"{what} {path!r}: cannot write in {str(p.parent)!r} ({error.strerror})"
        ) from None
    if p.exists() and not os.access(p, os.W_OK):
        raise UsageError(f"{what} {path!r}: not writable (permission denied)")
    return p


def distinct(outputs: dict[str, Path | None], inputs: dict[str, str | None]) -> None:
    """``UsageError`` when two outputs, or an output and an input, are the same file."""
    seen: dict[Path, str] = {}
    for what, path in outputs.items():
        if path is None:
            continue
        real = Path(os.path.realpath(path))
        if real in seen:
            raise UsageError(
                f"{what} and {seen[real]} name the same file {str(path)!r}; give each its own"
            )
        seen[real] = what
    for what, path in inputs.items():
        real = None if path is None else Path(os.path.realpath(path))
        if real in seen:
            raise UsageError(
                f"{seen[real]} {str(path)!r} would overwrite {what}; give it another name"
            )


def plot_suffixes() -> tuple[str, ...]:
    """The file suffixes matplotlib can write (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(f".{kind}" for kind in sorted(FigureCanvasBase.get_supported_filetypes()))


def input_file(path: str, what: str) -> Path:
    """``path`` as a ``Path`` when it names a regular file (after links) to read; else a
    ``UsageError`` saying what is there instead: nothing, a directory, a FIFO, a device."""
    from becca.files import file_kind

    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise UsageError(f"{what} {path!r}: no such file") from None
    except OSError as error:
        raise UsageError(f"{what} {path!r}: cannot read it ({error.strerror})") from None
    if not stat.S_ISREG(mode):
        raise UsageError(f"{what} {path!r} is {file_kind(mode)}, expected a file")
    return p


def existing_log(path: str) -> Path:
    """``path`` as a ``Path`` when it names a file (a log to read), else a ``UsageError``."""
    return input_file(path, "log")


@contextlib.contextmanager
def sigterm_as_ctrl_c():
    """SIGTERM raises ``KeyboardInterrupt`` inside: a benchmark or sweep ends as on Ctrl-C
    (finished cells kept, running ones stopped) instead of dying with its table half written.
    Yields a :class:`Stop`, whose ``status`` is the exit status of an interrupted command: 143
    after SIGTERM, else 130."""
    stop = Stop()

    def interrupt(number, frame):
        stop.sigterm = True
        raise KeyboardInterrupt

    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGTERM, previous)


class Stop:
    """What :func:`sigterm_as_ctrl_c` saw: whether SIGTERM came, and so the exit status."""

    def __init__(self) -> None:
        self.sigterm = False

    @property
    def status(self) -> int:
        return EXIT_TERMINATED if self.sigterm else EXIT_INTERRUPTED
