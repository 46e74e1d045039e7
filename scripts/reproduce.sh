#!/usr/bin/env bash
# The paper's runs at its scale (docs/reproduction.md): ale, stout, overpour and the tank,
# each with its physical preset and with `preset=paper` (Table 1 as the paper read it); then
# the figures set beside the paper's claims (`froth measure`), the plots (`froth plot`), the
# renders at four times and the layers (`froth render`). Hours on 2 cores: far beyond CI.
#
#   bash scripts/reproduce.sh                 # everything, into out/reproduce
#   bash scripts/reproduce.sh ale tank        # only these scenes
#   PREVIEW=1 bash scripts/reproduce.sh       # the same at preview resolution (and preview renders), into out/reproduce-preview
#   THREADS=1 bash scripts/reproduce.sh stout # each run on one core (default 0: all), e.g. two scenes at once
#   PRESETS=paper bash scripts/reproduce.sh stout
#                                             # only these presets (default "physical paper"); with
#                                             # THREADS=1, two scripts run a scene's two presets at once
#   SETUP=0 bash scripts/reproduce.sh ale     # without scripts/setup.sh first (its checks take a minute),
#                                             # e.g. beside a running reproduce.sh
#
# Each run's wall time and peak memory (GNU time) go into OUT/usage.tsv. A run that finished
# before is kept (delete its directory to run it again); one that was interrupted resumes from
# its newest checkpoint (`froth run --resume`); each part of a run has its row, the stopped ones
# marked "(stopped, exit N)".
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${SETUP:-1}" = 0 ] || bash scripts/setup.sh
FROTH=.venv/bin/froth
case "${PREVIEW:-0}" in
  0) PREVIEW_ARGS=(); RENDER_ARGS=(); OUT=${OUT:-out/reproduce} ;;
  1) PREVIEW_ARGS=(--preview); RENDER_ARGS=(--preview); OUT=${OUT:-out/reproduce-preview} ;;
  *) echo "froth: PREVIEW=${PREVIEW}: allowed 0 (full resolution) or 1 (previews)" >&2; exit 2 ;;
esac
read -r -a PRESETS <<< "${PRESETS:-physical paper}"
[ ${#PRESETS[@]} -gt 0 ] || { echo "froth: PRESETS is empty: allowed physical, paper or both" >&2; exit 2; }
for preset in "${PRESETS[@]}"; do
  case "$preset" in
    physical|paper) ;;
    *) echo "froth: PRESETS=${PRESETS[*]}: '$preset' is not a preset; allowed physical, paper or both" >&2; exit 2 ;;
  esac
done
SCENES=("$@")
[ ${#SCENES[@]} -gt 0 ] || SCENES=(ale stout overpour tank)
mkdir -p "$OUT"
USAGE="$OUT/usage.tsv"
[ -f "$USAGE" ] || printf 'run\twall_s\tpeak_rss_mb\n' > "$USAGE"
runs=()
for scene in "${SCENES[@]}"; do
  for preset in "${PRESETS[@]}"; do
    dir="$OUT/$scene-$preset"
    runs+=("$dir")
    if [ -f "$dir/.done" ]; then
      echo "froth: $dir done before; kept"
      continue
    fi
    sets=()
    [ "$preset" = paper ] && sets=(--set preset=paper)
    rc=0
    if compgen -G "$dir/checkpoints/*.ckpt" > /dev/null; then
      echo "froth: $dir was interrupted; resuming it"
      /usr/bin/time -f '%e %M' -o "$dir.time" "$FROTH" run --resume "$dir" --threads "${THREADS:-0}" || rc=$?
    else
      rm -rf "$dir"
      /usr/bin/time -f '%e %M' -o "$dir.time" "$FROTH" run "$scene" --threads "${THREADS:-0}" "${PREVIEW_ARGS[@]}" "${sets[@]}" --out "$dir" || rc=$?
    fi
    # GNU time's last line is the format's; before it, on a failure, "Command exited with ...".
    read -r wall kb < <(tail -n 1 "$dir.time")
    rm -f "$dir.time"
    if [ "$rc" -ne 0 ]; then
      # An interrupted part keeps its row: a resumed run's rows add up to the whole.
      printf '%s\t%s\t%s\n' "$dir (stopped, exit $rc)" "$wall" "$((kb / 1024))" >> "$USAGE"
      exit "$rc"
    fi
    printf '%s\t%s\t%s\n' "$dir" "$wall" "$((kb / 1024))" >> "$USAGE"
    touch "$dir/.done"
  done
done
"$FROTH" measure "${runs[@]}" --json "$OUT/measure.json" | tee "$OUT/measure.txt"
four_times() {  # run directory: the frames at a quarter, half, three quarters and the end
  local last=$(( $(ls "$1"/bubbles_*.ply | wc -l) - 1 ))
  local q=$(( last / 4 ))
  echo "$q $((2 * q)) $((3 * q)) $last"
}
for dir in "${runs[@]}"; do
  "$FROTH" plot "$dir" > /dev/null
  # Fig. 5's four times (Fig. 3's for the tank) and Fig. 4's layers at half the run.
  read -r f1 f2 f3 f4 <<< "$(four_times "$dir")"
  "$FROTH" render "$dir" "${RENDER_ARGS[@]}" --frames "$f1,$f2,$f3,$f4" --layers composite --quiet
  "$FROTH" render "$dir" "${RENDER_ARGS[@]}" --frames "$f2" --layers liquid,bubbles,foam,glass --quiet
done
# One sheet a scene: its four times, the physical preset's row over the paper's. A preset run
# by another reproduce.sh (PRESETS) has its row once it has finished and its images are there.
for scene in "${SCENES[@]}"; do
  items=()
  for preset in physical paper; do
    dir="$OUT/$scene-$preset"
    [ -f "$dir/.done" ] || continue
    row=()
    for f in $(four_times "$dir"); do
      image="$dir/render/composite/$(printf %05d "$f").png"
      [ -f "$image" ] || continue 2
      t=$(awk -F, -v f="$f" 'NR > 1 && $1 == f { printf "%.2f", $2 }' "$dir/stats.csv")
      row+=("$image=$scene, $preset, t = $t s")
    done
    items+=("${row[@]}")
  done
  [ ${#items[@]} -eq 0 ] || .venv/bin/python -m froth.sheet "$OUT/$scene-sheet.png" "${items[@]}" --columns 4 --width 320 > /dev/null
done
# Head height and generation rate over time, ale against stout, for each preset: only when
# both runs have finished (a run still going, or stopped, in another reproduce.sh is no figure).
for preset in physical paper; do
  if [ -f "$OUT/ale-$preset/.done" ] && [ -f "$OUT/stout-$preset/.done" ]; then
    "$FROTH" plot "$OUT/ale-$preset" "$OUT/stout-$preset" --compare "$OUT/ale-stout-$preset.png" > /dev/null
  fi
done
echo "froth: the runs, figures ($OUT/measure.txt, measure.json), plots and renders are in $OUT; usage in $USAGE"
