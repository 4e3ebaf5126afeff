"""The README's Python sweep example runs as written (in a scratch directory)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_readme_sweep_example_runs(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    (example,) = [block for block in blocks if "from testbed import sweep" in block]
    code_lines = [line for line in example.splitlines() if line.strip()]
    assert len(code_lines) <= 12  # the ten-line example stays short
    done = subprocess.run(
        [sys.executable, "-c", example],
        capture_output=True, text=True, timeout=300, cwd=tmp_path, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert (
        "| grid_1D" in done.stdout and (tmp_path / "out/sweeps/exploration/results.csv").is_file()
    )
    best = done.stdout.strip().splitlines()[-1]  # the best cell: world, config, normalized score
    assert best.split()[0] in ("grid_1D", "fruit") and "'exploration'" in best
