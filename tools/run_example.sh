#!/usr/bin/env bash
# The main job of the README: set up, then calibrate the shipped example bridge and write reports/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export MPLBACKEND=Agg
exec .venv/bin/python update_model.py "$@"
