#!/usr/bin/env bash
# Sets up froth on a fresh machine: a virtual environment in .venv with the Python
# dependencies, and the Rust engine built into the froth package (release mode).
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
cd "$(dirname "$0")/.."
# Python 3.11 where there is one: Blender's module (the Cycles renderer, below) needs it.
PY=${PYTHON:-$(command -v python3.11 || command -v python3)}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "maturin>=1.16,<2" "numpy>=1.24" "tqdm>=4.66" "pytest>=8" "hypothesis>=6.100" "matplotlib>=3.8" "pysplashsurf==0.14.1.0" \
  "mitsuba==3.9.1" "imageio-ffmpeg==0.8.2" "pillow>=10"
# What the tests read froth's files and check its stubs with: the readers of a pipeline
# (meshio, VTK through pyvista, plyfile, trimesh), usd-core and mypy's stubtest.
.venv/bin/python -m pip install --quiet "meshio==5.3.5" "plyfile==1.1.5" "trimesh==5.2.5" "pyvista==0.49.3" "vtk==9.7.2" \
  "usd-core==26.11" "mypy==2.5.0"
# Blender as a module, for Cycles, froth's default renderer. bpy 5.0.1 needs Python 3.11 and
# asks for numpy<2, which the rest of froth needs at 2: it goes in without its dependencies,
# none of which rendering uses (only Blender's audio module fails to load under NumPy 2).
if .venv/bin/python -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  .venv/bin/python -m pip install --quiet --no-deps "bpy==5.0.1"
else
  echo "setup: $(.venv/bin/python -V) is not Python 3.11, so Blender's bpy (the Cycles renderer) is not installed: render with froth render --renderer mitsuba" >&2
fi
VIRTUAL_ENV="$PWD/.venv" PATH="$PWD/.venv/bin:$PATH" maturin develop --release --quiet 2>&1 | grep -v '^$' | tail -n 3
