"""Every docs/ path the sources, scripts, tests and docs name exists (the neighbour search's
design note was named in its crate's comment for a long time before it was written)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"docs/[A-Za-z0-9_./-]+\.(?:md|png|json)")
WHERE = ["crates", "python", "scripts", "tests", "docs"]
SUFFIXES = {".rs", ".py", ".md", ".sh", ".toml"}


def named_paths():
    files = [ROOT / "README.md"]
    for top in WHERE:
        files += [p for p in (ROOT / top).rglob("*") if p.suffix in SUFFIXES and p.is_file()]
    for f in files:
        for m in LINK.finditer(f.read_text(errors="replace")):
            yield f.relative_to(ROOT), m.group(0).rstrip(".")


def test_every_named_docs_path_exists():
    pairs = list(named_paths())
    assert len(pairs) > 20, "the scan found the references"
    missing = sorted({(str(f), p) for f, p in pairs if not (ROOT / p).exists()})
    assert not missing, "named but missing: " + ", ".join(f"{p} (in {f})" for f, p in missing)
