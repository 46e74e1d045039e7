"""Reading a run directory: froth's binary PLY frames and the resolved scene."""

from __future__ import annotations

from pathlib import Path

_PLY_TYPES = {"float": "<f4", "float32": "<f4", "double": "<f8", "uint": "<u4", "uint32": "<u4", "int": "<i4", "uchar": "u1"}


class RunDirError(Exception):
    """A run directory that cannot be read (the message says why)."""


def read_ply(path: Path) -> dict:
    """The vertex columns (numpy arrays) of a binary little-endian PLY point frame written by froth."""
    import numpy as np  # here, not at import: the command line catches RunDirError from this module

    data = path.read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise RunDirError(f"{path}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise RunDirError(f"{path}: only binary little-endian PLY is read")
    n, fields = 0, []
    for line in header:
        parts = line.split()
        if parts[:2] == ["element", "vertex"]:
            n = int(parts[2])
        elif parts[:1] == ["property"] and len(parts) == 3:
            if parts[1] not in _PLY_TYPES:
                raise RunDirError(f"{path}: property type '{parts[1]}' is not one froth writes")
            fields.append((parts[2], _PLY_TYPES[parts[1]]))
    try:
        arr = np.frombuffer(data, dtype=np.dtype(fields), count=n, offset=end + len(b"end_header\n"))
    except ValueError:
        raise RunDirError(f"{path}: shorter than its header says ({n} vertices): a truncated file") from None
    return {name: arr[name] for name, _ in fields}


def particle_radius(run_dir: Path) -> float:
    """The liquid's particle radius [m] from the run's resolved scene.toml."""
    import tomllib

    try:
        with (run_dir / "scene.toml").open("rb") as f:
            return float(tomllib.load(f)["liquid"]["particle_radius"])
    except (OSError, KeyError, ValueError) as e:
        raise RunDirError(f"{run_dir}: cannot read the particle radius from scene.toml ({e})") from None


def frame_numbers(run_dir: Path) -> list[int]:
    """The numbers of a run's liquid frames (liquid_NNNNN.ply), in order."""
    return sorted(int(p.stem.split("_")[1]) for p in run_dir.glob("liquid_[0-9]*.ply"))


def run_scene(run_dir: Path):
    """The run's resolved scene (`scene.toml`), loaded and checked by the engine."""
    from froth import _froth

    path = run_dir / "scene.toml"
    if not path.is_file():
        raise RunDirError(f"{run_dir}: no scene.toml (is it a froth run directory? `froth run` writes one)")
    return _froth.load_scene(str(path))
