#!/usr/bin/env bash
# Set everything up, check the format and the lint of the whole tree (ruff, configured in
# pyproject.toml), then run the test suite. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
.venv/bin/ruff format --check .
.venv/bin/ruff check .
exec .venv/bin/python -m pytest -q "$@"
