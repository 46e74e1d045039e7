#!/usr/bin/env bash
# Sets up froth on a fresh machine: a virtual environment in .venv with the Python
# dependencies, and the Rust engine built into the froth package (release mode).
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.16,<2" "numpy>=1.24" "tqdm>=4.66" "pytest>=8" "hypothesis>=6.100" "matplotlib>=3.8" "pysplashsurf==0.14.1.0" \
  "mitsuba==3.9.1" "imageio-ffmpeg==0.8.2" "pillow>=10"
VIRTUAL_ENV="$PWD/.venv" PATH="$PWD/.venv/bin:$PATH" maturin develop --release --quiet 2>&1 | grep -v '^$' | tail -n 3
