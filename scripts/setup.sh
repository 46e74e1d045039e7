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
# Everything pyproject.toml names: the core (numpy, tqdm), every extra (plot, render, usd,
# cluster) and the test tools: what the tests read froth's files and check its stubs and wheel
# with (the readers of a pipeline: meshio, VTK through pyvista, plyfile, trimesh; usd-core, mypy's
# stubtest, auditwheel). Blender's module goes in below, froth itself last.
REQS=$(.venv/bin/python - <<'EOF'
import tomllib
p = tomllib.load(open("pyproject.toml", "rb"))["project"]
reqs = p["dependencies"] + [r for extra in p["optional-dependencies"].values() for r in extra]
print("\n".join(r for r in dict.fromkeys(reqs) if not r.startswith(("froth", "bpy"))))
EOF
)
.venv/bin/python -m pip install --quiet "maturin>=1.16,<2" "vtk==9.7.2" -r <(printf '%s\n' "$REQS")
# Blender as a module, for Cycles, froth's default renderer (the blender extra). bpy 5.0.1 needs
# Python 3.11 and asks for numpy<2 (`pip install 'froth[blender]'` resolves to NumPy 1.26); here it
# goes in without its dependencies beside NumPy 2, none of them used in rendering (only Blender's
# audio module fails to load under NumPy 2).
if .venv/bin/python -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  .venv/bin/python -m pip install --quiet --no-deps "bpy==5.0.1"
else
  echo "setup: $(.venv/bin/python -V) is not Python 3.11, so Blender's bpy (the Cycles renderer) is not installed: render with froth render --renderer mitsuba" >&2
fi
bash scripts/install-engine.sh
