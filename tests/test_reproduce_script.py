"""scripts/reproduce.sh with stand-ins for froth and python: which runs it makes, keeps and
compares."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT

pytestmark = pytest.mark.skipif(not Path("/usr/bin/time").exists(), reason="reproduce.sh times its runs with GNU time")

# A stand-in froth: logs its arguments; `run` writes five frames and their stats.
FAKE_FROTH = r"""#!/usr/bin/env bash
echo "froth $*" >> "$LOG"
if [ "$1" = run ]; then
  out=""; prev=""
  for a in "$@"; do [ "$prev" = --out ] && out="$a"; prev="$a"; done
  mkdir -p "$out"
  printf 'frame,time\n' > "$out/stats.csv"
  for f in 0 1 2 3 4; do touch "$out/bubbles_0000$f.ply"; echo "$f,0.$f" >> "$out/stats.csv"; done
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
