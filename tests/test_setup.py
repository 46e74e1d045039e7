"""scripts/install-engine.sh (the last step of scripts/setup.sh) puts the engine library in as a
new file, so that a froth still running from the checkout keeps the library it has mapped."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT


@pytest.fixture
def checkout(tmp_path):
    """A checkout's layout with the install script, an engine library 'old', and a stand-in
    for maturin that, as maturin does, writes the new library over the old path in place."""
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "install-engine.sh", tmp_path / "scripts")
    (tmp_path / "python" / "froth").mkdir(parents=True)
    (tmp_path / "python" / "froth" / "_froth.abi3.so").write_text("old")
    fake = tmp_path / "fake-maturin"
    fake.write_text('#!/usr/bin/env bash\nset -e\n[ -z "$FAIL" ] || exit 1\nprintf new > python/froth/_froth.abi3.so\n')
    fake.chmod(0o755)
    return tmp_path


def _install(checkout: Path, **env) -> int:
    return subprocess.run(["bash", "scripts/install-engine.sh"], cwd=checkout,
                          env={**os.environ, "MATURIN": str(checkout / "fake-maturin"), **env}).returncode


def test_a_running_froth_keeps_its_library_through_a_rebuild(checkout):
    # Regression: setup.sh ran `maturin develop`, which rewrote python/froth/_froth.abi3.so in
    # place (its inode stayed 10519094 here); a run from the checkout, with the library
    # mapped, would then have its pages changed under it.
    so = checkout / "python" / "froth" / "_froth.abi3.so"
    with so.open() as held:  # a running froth's mapping
        inode = os.fstat(held.fileno()).st_ino
        assert _install(checkout) == 0
        assert held.read() == "old", "the library in use was written over"
    assert so.read_text() == "new" and so.stat().st_ino != inode
    assert sorted(p.name for p in so.parent.iterdir()) == ["_froth.abi3.so"]


def test_a_failed_build_leaves_the_library_there_was(checkout):
    so = checkout / "python" / "froth" / "_froth.abi3.so"
    assert _install(checkout, FAIL="1") != 0
    assert so.read_text() == "old"
    assert sorted(p.name for p in so.parent.iterdir()) == ["_froth.abi3.so"]
