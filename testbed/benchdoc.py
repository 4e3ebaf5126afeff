"""Write a benchmark's results into its own section of docs/benchmarks.md.

Each benchmark script owns one section (one table), delimited by HTML comments, and
replaces only that section, so scripts can be rerun in any order and the file holds the
current run of each table; older runs stay in git. Every section is stamped with the date,
the commit (and whether the tree had uncommitted changes) and the machine it was measured on.
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import subprocess
from pathlib import Path


def docs_dir() -> Path:
    """The ``docs/`` the benchmarks write to: the checkout's this module runs from, else ``./docs``.

    An installed package (a wheel in site-packages) has no docs of its own, so there
    ``becca bench --doc`` writes ``docs/benchmarks.md`` under the current directory.
    """
    checkout = Path(__file__).resolve().parents[1]
    if (checkout / "pyproject.toml").is_file() and (checkout / "docs").is_dir():
        return checkout / "docs"
    return Path.cwd() / "docs"


DOC = docs_dir() / "benchmarks.md"
HEADER = (
    "# Benchmarks\n\nEvery table here is the current run of the script named in its section, "
    "stamped with the date, the commit and the machine it ran on; older runs are in git.\n"
)


def machine() -> str:
    """A one-line description of this machine: CPU model, cores, memory, OS, Python."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return f"{cpu}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def revision() -> str | None:
    """The git commit the code ran from, with ``-dirty`` when the working tree has changes; None outside git."""
    try:
        done = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=Path(__file__).resolve().parents[1],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


def commit_note() -> str:
    """The commit as the stamp says it: ``commit c7b5b04``, ``commit c7b5b04 with uncommitted
    changes``, or ``no git commit`` (an installed package)."""
    found = revision()
    if found is None:
        return "no git commit"
    if found.endswith("-dirty"):
        return f"commit {found.removesuffix('-dirty')} with uncommitted changes"
    return f"commit {found}"


def stamp() -> str:
    """The line under every section: the date, the commit (:func:`commit_note`) and the machine."""
    return f"Measured {datetime.date.today().isoformat()} at {commit_note()} on {machine()}."


def update_section(name: str, markdown: str, doc: Path = DOC) -> None:
    """Replace (or append) the section ``name`` of ``doc`` with ``markdown`` plus a date/machine stamp."""
    doc.parent.mkdir(parents=True, exist_ok=True)
    text = doc.read_text() if doc.exists() else HEADER
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    block = f"{begin}\n{markdown.rstrip()}\n\n_{stamp()}_\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    text = (
        pattern.sub(lambda _: block, text)
        if pattern.search(text)
        else text.rstrip() + "\n\n" + block + "\n"
    )
    tmp = doc.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(doc)
