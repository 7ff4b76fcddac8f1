#!/usr/bin/env bash
# Set up a fresh machine for fe_update: Debian libraries, a virtualenv in .venv, the package.
# Idempotent: a second run only checks. Used by tools/run_example.sh, tools/test.sh and .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
for pkg in libblas3 liblapack3; do   # OpenSeesPy (the verification peer) links against them
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
# headless Chromium opens every HTML report in the tests (tests/report/test_browser.py)
dpkg -s chromium >/dev/null 2>&1 || need_apt+=(chromium)
if [ ${#need_apt[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

PY=${PYTHON:-}
if [ -z "$PY" ]; then
  for cand in python3.11 python3.12 python3 python; do
    if command -v "$cand" >/dev/null 2>&1; then PY=$cand; break; fi
  done
fi
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.fe_update_installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[test]"
  touch "$stamp"
fi
