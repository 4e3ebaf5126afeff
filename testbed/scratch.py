"""Private temporary directories that a killed process cannot leak for good.

:func:`scratch_dir` makes ``becca-KIND-PID-XXXXXXXX`` in the system's temporary directory (the
agent snapshots the recorder attaches, the copies report and ``load_snapshot`` read back). A
process killed while one exists leaves it behind; the next call for the same ``KIND`` removes
every such directory whose process no longer runs, the rule :mod:`becca.files` applies to the
``.tmp`` files beside saves.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from becca.files import glob_escape, process_running


def scratch_dir(kind: str, *, keep: bool = False) -> tempfile.TemporaryDirectory | Path:
    """A new directory ``becca-KIND-PID-XXXXXXXX``, after removing the stale ones of ``kind``.

    A ``TemporaryDirectory`` (removed when its ``with`` block ends), or with ``keep`` the
    ``Path`` of one left for the caller (removed once this process has gone).
    """
    remove_stale(kind)
    prefix = f"becca-{kind}-{os.getpid()}-"
    if keep:
        return Path(tempfile.mkdtemp(prefix=prefix))
    return tempfile.TemporaryDirectory(prefix=prefix)


def remove_stale(kind: str, directory: str | os.PathLike | None = None) -> list[Path]:
    """Remove the ``becca-KIND-PID-*`` directories (in ``directory``, default the system's
    temporary directory) whose process no longer runs; return those removed."""
    root = Path(directory if directory is not None else tempfile.gettempdir())
    prefix = f"becca-{kind}-"
    removed = []
    try:
        candidates = list(root.glob(f"{glob_escape(prefix)}*"))
    except OSError:
        return removed
    for candidate in candidates:
        pid_text = candidate.name[len(prefix) :].split("-", 1)[0]
        if not pid_text.isdigit() or process_running(int(pid_text)) or not candidate.is_dir():
            continue
        shutil.rmtree(candidate, ignore_errors=True)
        if not candidate.exists():
            removed.append(candidate)
    return removed
