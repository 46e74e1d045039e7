#!/usr/bin/env bash
# The main job: set up, then simulate the preview ale pour end to end, reconstruct its
# liquid surfaces and plot it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/froth run ale --preview --out out/ale-preview "$@"
.venv/bin/froth surface out/ale-preview
.venv/bin/froth plot out/ale-preview > /dev/null
echo "frames, surface meshes, stats.csv and scene.toml are in out/ale-preview; plots in out/ale-preview/plots"
