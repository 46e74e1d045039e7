"""The scenes shipped with froth, found by name."""

from __future__ import annotations

import tomllib
from pathlib import Path

SCENES_DIR = Path(__file__).parent / "scenes"


class UnknownSceneError(FileNotFoundError):
    """A scene reference that is neither a file nor a shipped scene's name."""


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


def scene_path(ref: str) -> Path:
    """A shipped scene by name, or a scene file by path."""
    p = Path(ref)
    if p.suffix == ".toml" or p.exists() or "/" in ref:
        return p
    cand = SCENES_DIR / f"{ref}.toml"
    if cand.exists():
        return cand
    names = ", ".join(shipped_scenes())
    raise UnknownSceneError(f"'{ref}' is neither a scene file nor a shipped scene; shipped: {names}")
