#!/usr/bin/env bash
# The main job: set up, then simulate the preview ale pour end to end, reconstruct its
# liquid surfaces, render every frame's composite and every tenth frame's layers (liquid,
# bubbles, foam, glass), make a video of the composite and plot the run. `froth render RUN
# --preview` alone renders every layer of every frame.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
RUN=out/ale-preview
.venv/bin/froth run ale --preview --out "$RUN" "$@"
.venv/bin/froth surface "$RUN"
.venv/bin/froth render "$RUN" --preview --layers composite
.venv/bin/froth render "$RUN" --preview --frames 0::10 --layers liquid,bubbles,foam,glass
.venv/bin/froth video "$RUN"
.venv/bin/froth plot "$RUN" > /dev/null
echo "froth: the preview ale pour is in $RUN:"
echo "  frames (liquid_*, bubbles_*: PLY and VTU), surface meshes (surface_*.ply), stats.csv, scene.toml"
echo "  renders: $RUN/render/composite/NNNNN.png (every frame), $RUN/render/{liquid,bubbles,foam,glass}/NNNNN.png (every tenth)"
echo "  video:   $RUN/composite.mp4"
echo "  plots:   $RUN/plots/*.png"
