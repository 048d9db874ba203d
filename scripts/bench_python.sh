#!/usr/bin/env bash
# Times scipy.signal.lsim and python-control's forced_response against `stewart timing` (and
# `stewart simulate --format summary` as a whole process) on the same
# system and the same N, in one run, and prints the ratios. Makes its own venv under target/.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/bench-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy control
fi
cargo build -q --release -p stewart-cli
exec "$venv/bin/python" scripts/bench_python.py target/release/stewart
