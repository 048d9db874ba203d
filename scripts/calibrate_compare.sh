#!/usr/bin/env bash
# Calibrates the same data sets with `stewart calibrate` and with scipy.optimize.least_squares around
# scipy.signal.lsim in one run; prints estimates, their relative difference and the times. Makes its own
# venv under target/. Extra arguments go to the Python script (e.g. --repeats 5, --keep-csv DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/cal-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy
fi
cargo build -q --release -p stewart-cli
exec "$venv/bin/python" scripts/calibrate_compare.py target/release/stewart "$@"
