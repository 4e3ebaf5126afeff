"""Shell completion of ``becca``: bash with argcomplete's registration line, as the README gives it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
SCRIPT = """
eval "$(register-python-argcomplete becca)"
function="$(complete -p becca | sed -E 's/.*-F ([^ ]+).*/\\1/')"
COMP_LINE="$LINE"; COMP_POINT=${#COMP_LINE}; read -r -a COMP_WORDS <<< "$LINE"
[[ "$LINE" == *" " ]] && COMP_WORDS+=("")
COMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))
"$function" becca "${COMP_WORDS[$COMP_CWORD]}" "${COMP_WORDS[$COMP_CWORD - 1]}"
printf '%s\\n' "${COMPREPLY[@]}"
"""


def complete(line: str, cwd) -> list[str]:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}", "LINE": line}
    done = subprocess.run(
        [shutil.which("bash") or "bash", "-c", SCRIPT],
        capture_output=True, text=True, timeout=120, cwd=cwd, env=env, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return [word.strip() for word in done.stdout.splitlines() if word.strip()]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("becca ru", ["run"]),
        ("becca run mu", ["mural", "mural_2d"]),
        ("becca run mural --st", ["--steps"]),
        ("becca check-world gy", ["gym:"]),
        ("becca export log.mcap --mi", ["--minari"]),
    ],
)
def test_bash_completes_commands_worlds_and_options(tmp_path, line, expected):
    assert complete(line, tmp_path) == expected
