#!/usr/bin/env bash
# The test command of the README (and of .ci/run): set up, then run the whole suite, slow cases included.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export MPLBACKEND=Agg
# the layer contract of docs/architecture.md (import-linter, configured in pyproject.toml)
.venv/bin/lint-imports --no-cache
exec .venv/bin/python -m pytest tests -q "$@"
