"""docs/ecosystem.md shows examples/sb3_mural.py as it is (the example itself needs the ppo extra)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_stable_baselines3_example_on_the_page_is_the_script():
    script = (ROOT / "examples" / "sb3_mural.py").read_text()
    body = script[script.index('"""', 3) + 3 :].strip()  # after the module docstring
    page = (ROOT / "docs" / "ecosystem.md").read_text()
    assert f"```python\n{body}\n```" in page
    ast.parse(script)  # and it is Python
    code_lines = [line for line in body.splitlines() if line.strip() and not line.startswith("#")]
    assert len(code_lines) <= 22  # the "20-line" example stays short
