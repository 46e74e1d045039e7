"""scripts/reproduce.sh with stand-ins for froth and python: which runs it makes, keeps and
compares."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT

pytestmark = pytest.mark.skipif(not Path("/usr/bin/time").exists(), reason="reproduce.sh times its runs with GNU time")

# A stand-in froth: logs its arguments; `run` writes five frames and their stats, `render` an
# empty image for each frame and layer asked for.
FAKE_FROTH = r"""#!/usr/bin/env bash
echo "froth $*" >> "$LOG"
out=""; frames=""; layers=""; prev=""
for a in "$@"; do
  case "$prev" in --out) out="$a" ;; --frames) frames="$a" ;; --layers) layers="$a" ;; esac
  prev="$a"
done
if [ "$1" = run ]; then
  mkdir -p "$out"
  printf 'frame,time\n' > "$out/stats.csv"
  for f in 0 1 2 3 4; do touch "$out/bubbles_0000$f.ply"; echo "$f,0.$f" >> "$out/stats.csv"; done
elif [ "$1" = render ]; then
  for layer in ${layers//,/ }; do
    mkdir -p "$2/render/$layer"
    for f in ${frames//,/ }; do touch "$2/render/$layer/$(printf %05d "$f").png"; done
  done
fi
"""


@pytest.fixture
def checkout(tmp_path):
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "reproduce.sh", tmp_path / "scripts")
    bin_ = tmp_path / ".venv" / "bin"
    bin_.mkdir(parents=True)
    for name, text in [("froth", FAKE_FROTH), ("python", '#!/usr/bin/env bash\necho "python $*" >> "$LOG"\n')]:
        (bin_ / name).write_text(text)
        (bin_ / name).chmod(0o755)
    return tmp_path


def _reproduce(checkout: Path, *scenes: str) -> list[str]:
    log = checkout / "log"
    log.unlink(missing_ok=True)
    r = subprocess.run(["bash", "scripts/reproduce.sh", *scenes], cwd=checkout, capture_output=True, text=True,
                       env={**os.environ, "SETUP": "0", "LOG": str(log)})
    assert r.returncode == 0, r.stderr
    return log.read_text().splitlines()


def test_ale_against_stout_waits_for_both_runs_to_finish(checkout):
    # Regression: `reproduce.sh ale`, run while another reproduce.sh was still making the
    # stout, plotted the ale against the stout's unfinished directory (out/reproduce/
    # ale-stout-physical.png, 2026-12-24, the stout at 2.1 s of 3.5).
    out = checkout / "out" / "reproduce"
    (out / "stout-physical" / "checkpoints").mkdir(parents=True)
    (out / "stout-physical" / "stats.csv").write_text("frame,time\n0,0\n")
    log = _reproduce(checkout, "ale")
    runs = [line for line in log if line.startswith("froth run")]
    assert len(runs) == 2 and all(" ale " in line for line in runs), runs
    assert not [line for line in log if "--compare" in line], log
    # Both stouts finished: the ales are kept, and each preset's pair is compared.
    for preset in ("physical", "paper"):
        (out / f"stout-{preset}").mkdir(exist_ok=True)
        (out / f"stout-{preset}" / ".done").touch()
    log = _reproduce(checkout, "ale")
    assert not [line for line in log if line.startswith("froth run")], log
    compares = [line for line in log if "--compare" in line]
    assert len(compares) == 2, log
    assert any("ale-stout-physical.png" in line for line in compares)
    assert any("ale-stout-paper.png" in line for line in compares)


def _reproduce_presets(checkout: Path, presets: str, *scenes: str) -> subprocess.CompletedProcess:
    log = checkout / "log"
    log.unlink(missing_ok=True)
    return subprocess.run(["bash", "scripts/reproduce.sh", *scenes], cwd=checkout, capture_output=True, text=True,
                          env={**os.environ, "SETUP": "0", "LOG": str(log), "PRESETS": presets})


def _runs_and_sheets(checkout: Path, presets: str, scene: str) -> tuple[list[str], list[str]]:
    r = _reproduce_presets(checkout, presets, scene)
    assert r.returncode == 0, r.stderr
    log = (checkout / "log").read_text().splitlines()
    return [line for line in log if line.startswith("froth run")], [line for line in log if "froth.sheet" in line]


def test_presets_split_a_scene_between_two_scripts(checkout):
    # PRESETS=paper runs only the paper preset, and its sheet has the paper's row alone; the
    # physical preset's script, finishing later, lays out both rows.
    runs, sheets = _runs_and_sheets(checkout, "paper", "overpour")
    assert runs == ["froth run overpour --threads 0 --set preset=paper --out out/reproduce/overpour-paper"], runs
    assert len(sheets) == 1 and "physical" not in sheets[0] and sheets[0].count("paper, t =") == 4, sheets
    runs, sheets = _runs_and_sheets(checkout, "physical", "overpour")
    assert runs == ["froth run overpour --threads 0 --out out/reproduce/overpour-physical"], runs
    assert len(sheets) == 1 and sheets[0].count("physical, t =") == 4 and sheets[0].count("paper, t =") == 4, sheets
    assert sheets[0].index("physical, t =") < sheets[0].index("paper, t =")
    # A finished run whose images another script has not yet rendered has no row.
    shutil.rmtree(checkout / "out" / "reproduce" / "overpour-physical" / "render")
    runs, sheets = _runs_and_sheets(checkout, "paper", "overpour")
    assert not runs and len(sheets) == 1 and "physical" not in sheets[0], (runs, sheets)


@pytest.mark.parametrize("presets", [" ", "paper wild", "Physical"])
def test_presets_outside_the_two_are_refused(checkout, presets):
    r = _reproduce_presets(checkout, presets, "ale")
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "PRESETS" in r.stderr and "allowed physical, paper or both" in r.stderr, r.stderr
    assert not (checkout / "out" / "reproduce" / "ale-physical").exists()
