#!/usr/bin/env bash
# Makes the pictures of docs/gallery/ with froth's own commands: the preview ale, stout,
# overpour and tank runs (simulated unless their last frame is there), rendered by Cycles at
# 400 px with the final quality's samples (denoised) at four times each, the ale's layers at
# t = 2 s, the ale's plots and the ale and stout side by side. (docs/gallery/mitsuba/ keeps the
# pictures Mitsuba made before, for comparison.) About 8 minutes on a 2-core machine, half of
# it the four simulations (docs/gallery/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
# SETUP=0: without scripts/setup.sh first (its checks take a minute).
[ "${SETUP:-1}" = 0 ] || bash scripts/setup.sh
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
sim stout 105
sim overpour 120
sim tank 60
shot ale 15,30,60,90 composite
shot stout 15,30,60,105 composite
shot overpour 60,75,90,120 composite
shot tank 15,30,45,60 composite
shot ale 60 liquid,bubbles,foam,glass
copy() {  # scene, frames
  for f in $2; do cp "out/gallery/$1/composite/$(printf %05d "$f").png" "$G/${1}_frame$f.png"; done
}
copy ale "15 30 60 90"
copy stout "15 30 60 105"
copy overpour "60 75 90 120"
copy tank "15 30 45 60"
for l in liquid bubbles foam glass; do cp "out/gallery/ale/$l/00060.png" "$G/ale_frame60_$l.png"; done
$F plot out/ale-preview > /dev/null
cp out/ale-preview/plots/summary.png "$G/ale_plots.png"
$F plot out/ale-preview out/stout-preview --compare "$G/ale_stout.png" > /dev/null
echo "froth: pictures in $G"
