"""docs/python.md's examples run, in order, in one interpreter (as a reader would paste them),
and print what the page says they print."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_python_page_examples_run(tmp_path):
    text = (ROOT / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 6
    script = tmp_path / "examples.py"
    script.write_text("\n".join(blocks))
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    out = p.stdout.splitlines()
    assert "bubbles.restitution 2" in out
    assert "2 is out of range; allowed (0, 1]" in out
    assert any(l.startswith("frame 3: t = 0.100 s,") for l in out), out
    # The gas budget holds to rounding after the gas was written.
    budget = [float(l) for l in out if re.fullmatch(r"[0-9.e+-]+", l)]
    assert budget and budget[0] < 1e-12
    assert "ok" in out  # froth verify found nothing wrong with the run written from Python
    assert any(l.startswith("velocities = 3 values: one per liquid particle") for l in out)
