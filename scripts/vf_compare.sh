#!/usr/bin/env bash
# Fits the same frequency responses with `stewart fit` and scikit-rf's VectorFitting in one run and prints
# a table per data set (poles vs truth, relative RMS error vs data, time). Makes its own venv under target/.
# Extra arguments go to the Python script (e.g. --skrf-only, --repeats 7, --keep-csv DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/vf-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scikit-rf==2.2.0
fi
skrf_only=0
for a in "$@"; do [ "$a" = "--skrf-only" ] && skrf_only=1; done
if [ "$skrf_only" = 0 ]; then
  cargo build -q --release -p stewart-cli
fi
exec "$venv/bin/python" scripts/vf_compare.py target/release/stewart "$@"
