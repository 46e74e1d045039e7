#!/usr/bin/env bash
# Makes the pictures of docs/gallery/ with froth's own commands: the preview ale, stout and
# tank runs (simulated unless their last frame is there), rendered by Cycles at 400 px with the
# final quality's samples (denoised) at four times each, the ale's layers at t = 2 s, and the
# ale's plots. (docs/gallery/mitsuba/ keeps the pictures Mitsuba made before, for comparison.)
# About 15 minutes on a 2-core machine, most of it the three simulations (docs/gallery/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
F=.venv/bin/froth
G=docs/gallery
mkdir -p "$G"
sim() {  # scene, last frame
  if [ ! -f "out/$1-preview/liquid_$(printf %05d "$2").ply" ]; then
    $F run "$1" --preview --out "out/$1-preview" --quiet
  fi
}
shot() {  # scene, frames (comma list), layers
  $F render "out/$1-preview" --frames "$2" --layers "$3" --size 400 --out "out/gallery/$1" --quiet
}
sim ale 90
sim stout 90
sim tank 60
shot ale 15,30,60,90 composite
shot stout 15,30,60,90 composite
shot tank 15,30,45,60 composite
shot ale 60 liquid,bubbles,foam,glass
for s in ale stout; do
  for f in 15 30 60 90; do cp "out/gallery/$s/composite/000$f.png" "$G/${s}_frame$f.png"; done
done
for f in 15 30 45 60; do cp "out/gallery/tank/composite/000$f.png" "$G/tank_frame$f.png"; done
for l in liquid bubbles foam glass; do cp "out/gallery/ale/$l/00060.png" "$G/ale_frame60_$l.png"; done
$F plot out/ale-preview > /dev/null
cp out/ale-preview/plots/summary.png "$G/ale_plots.png"
echo "froth: pictures in $G"
