"""Writing a file so that a crash, a kill or a concurrent writer never leaves it half written.

:func:`atomic_write` writes beside the target under a temporary name that carries the
writer's process id (``NAME.PID.XXXXXXXX.tmp``), flushes it to disk and renames it over
the target. A writer killed mid-write leaves only its temporary file, which the next
write to the same target removes once that process is gone. Only regular files are
replaced: a directory, a device node, a FIFO or a socket at the target is refused.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO


def check_replaceable(path: str | os.PathLike, what: str = "output") -> Path:
    """Return ``path`` with symlinks resolved; ``ValueError`` when something other than a regular file is there."""
    real = Path(os.path.realpath(path))
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        return real
    if not stat.S_ISREG(mode):
        kind = "a directory" if stat.S_ISDIR(mode) else "not a regular file"
        raise ValueError(f"{what} {str(path)!r} is {kind}; only a regular file is replaced")
    return real


_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words: 'a regular file', 'a FIFO', ..."""
    return next((kind for test, kind in _KINDS if test(mode)), "a regular file")


def open_regular(path: str | os.PathLike, what: str = "input") -> BinaryIO:
    """Open ``path`` for binary reading; ``ValueError`` unless it is a regular file (after links).

    A device (``/dev/zero``) would be read without end and a FIFO would block until written
    to: it is opened without blocking and refused, from the open file's own status, with one
    line naming the file. ``FileNotFoundError`` when there is nothing at ``path``.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise
    except OSError as error:
        raise ValueError(f"{path}: cannot open the {what} ({error.strerror})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        link = f" (a link to {os.path.realpath(path)})" if os.path.islink(path) else ""
        raise ValueError(
            f"{path}{link}: {file_kind(mode)}, not a regular file; the {what} must be a regular file"
        )
    if hasattr(os, "set_blocking"):
        os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def _temporary_prefix(path: Path) -> str:
    return f"{path.name}."


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files of :func:`atomic_write` for ``path`` whose writer no longer runs.

    Returns the files removed. A temporary file of a process that is still running
    (another writer at work) is left alone.
    """
    path = Path(path)
    removed = []
    prefix = _temporary_prefix(path)
    try:
        candidates = list(path.parent.glob(f"{glob_escape(prefix)}*.tmp"))
    except OSError:
        return removed
    for candidate in candidates:
        pid_text = candidate.name[len(prefix) :].split(".", 1)[0]
        if not pid_text.isdigit() or process_running(int(pid_text)):
            continue
        with contextlib.suppress(OSError):
            candidate.unlink()
            removed.append(candidate)
    return removed


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters escaped."""
    return "".join(f"[{c}]" if c in "*?[" else c for c in text)


def process_running(pid: int) -> bool:
    """Whether a process with id ``pid`` runs on this machine (this one included)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, what: str = "output") -> Iterator[BinaryIO]:
    """Open a binary file that replaces ``path`` when the ``with`` block ends without an error.

    On an error (or Ctrl-C) inside the block the temporary file is removed and
    ``path`` keeps what it had. Raises ``ValueError`` when ``path`` is there and is not
    a regular file. The parent directory is created when missing.
    """
    target = check_replaceable(path, what)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target)
    fd, tmp = tempfile.mkstemp(
        prefix=f"{_temporary_prefix(target)}{os.getpid()}.", suffix=".tmp", dir=target.parent
    )
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        check_replaceable(target, what)  # nothing else took its place meanwhile
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
