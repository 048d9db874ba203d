#!/usr/bin/env bash
# Writes statsmodels' Ljung-Box statistics on fixed series as the model tests' reference
# (crates/stewart-model/tests/model/reference/ljung_box.json). Makes its own venv under target/.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/sm-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q statsmodels
fi
exec "$venv/bin/python" scripts/ljung_box_compare.py "$@"
