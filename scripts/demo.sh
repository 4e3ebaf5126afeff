#!/usr/bin/env bash
# Set everything up and run the main job: BECCA learning the paper's mural task.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
mkdir -p out
exec .venv/bin/becca run mural --steps 10000 --seed 0 --plot out/mural-reward.png "$@"
