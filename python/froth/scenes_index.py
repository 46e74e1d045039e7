"""The scenes shipped with froth, found by name."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

SCENES_DIR = Path(__file__).parent / "scenes"


from froth.errors import UnknownSceneError  # noqa: F401  (raised here; its home is froth.errors)


def shipped_scenes() -> dict[str, str]:
    """Shipped scene names and their one-line descriptions."""
    out = {}
    for p in sorted(SCENES_DIR.glob("*.toml")):
        try:
            with p.open("rb") as f:
                d = tomllib.load(f)
            out[p.stem] = str(d.get("description", "")).strip().splitlines()[0] if d.get("description") else ""
        except (OSError, tomllib.TOMLDecodeError):
            out[p.stem] = "(unreadable)"
    return out


def scene_path(ref: str | os.PathLike) -> Path:
    """A shipped scene by name, or a scene file by path (`str` or `os.PathLike`)."""
    if not isinstance(ref, str):
        return Path(ref)
    p = Path(ref)
    # A bare name is a shipped scene's unless a file of that name is here: a folder named like
    # one (`ale/`, an earlier run's output) is not a scene file.
    cand = SCENES_DIR / f"{ref}.toml"
    if p.suffix == ".toml" or p.is_file() or "/" in ref or (p.exists() and not cand.is_file()):
        return p
    if cand.is_file():
        return cand
    names = ", ".join(shipped_scenes())
    raise UnknownSceneError(f"'{ref}' is neither a scene file nor a shipped scene; shipped: {names}")
