"""The run directory: its file names, reading what is in it (checked, so that a damaged file is
named instead of ending in a traceback), and making it ready for a new run.

Every reader here raises `RunDirError` with the file and what is wrong with it; the command
line turns that into exit status 2 and one line.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import sys
import unicodedata
from pathlib import Path

from froth.errors import FrothError

# PLY scalar types by name (both spellings of the standard), little-endian.
_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "<i2", "int16": "<i2", "ushort": "<u2", "uint16": "<u2",
    "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4",
    "float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8",
}

# The columns of froth's point frames (crates/froth-py's write_frame): name -> kind, "f" a
# floating-point value that must be finite, "i" an integer. A frame may hold more columns.
_VEC = ("velocity_x", "velocity_y", "velocity_z")
LIQUID_COLUMNS = {"x": "f", "y": "f", "z": "f", "id": "i", **{v: "f" for v in _VEC}, "density": "f", "pressure": "f", "gas": "f"}
BUBBLE_COLUMNS = {"x": "f", "y": "f", "z": "f", "id": "i", "radius": "f", **{v: "f" for v in _VEC}, "dry": "i", "age": "f", "gas": "f"}
FRAME_KINDS = {"liquid": LIQUID_COLUMNS, "bubbles": BUBBLE_COLUMNS}

FRAME_RE = re.compile(r"(liquid|bubbles)_(\d+)\.(ply|vtu)")
SURFACE_RE = re.compile(r"surface_(\d+)\.ply")
# The solids' meshes (froth.solids): solid_NAME.ply / .vtu at rest, solid_NAME_NNNNN.ply / .vtu
# per frame where a solid moves, solid_NAME.pvd their ParaView index. Which names are froth's
# the run's scene.toml says (`solid_stems`, `solid_file`): a user's solid_final.ply is not.
SOLID_RE = re.compile(r"solid_.+\.(ply|vtu|pvd)")
# The USD stage a run with "usd" in output.formats writes at its end (froth.usd).
STAGE_NAME = "stage.usdc"
# Temporary files of an atomic write: `.NAME.partial` (froth-io, surfaces, plots, renders) and
# `.STEM.partial.mp4` (videos, whose encoder picks the container by the extension).
PARTIAL_RE = re.compile(r"\..+\.partial(\.[A-Za-z0-9]+)?")
PLOT_NAMES = ("bubble_counts.png", "gas_budget.png", "head.png", "bubble_sizes.png", "summary.png")
RENDER_LAYERS = ("liquid", "bubbles", "foam", "glass", "composite")
VIDEO_RE = re.compile(r"(liquid|bubbles|glass|composite)(-.+)?\.mp4")
RUN_FILES = ("liquid.pvd", "bubbles.pvd", "stats.csv", STAGE_NAME)


class RunDirError(FrothError):
    """A run directory that cannot be read or used (the message says why)."""


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except IsADirectoryError:
        raise RunDirError(f"{path}: a directory, not a frame file") from None
    except FileNotFoundError:
        raise RunDirError(f"{path}: no such file") from None
    except OSError as e:
        raise RunDirError(f"{path}: cannot be read ({e.strerror or e})") from None


def engine_text(value, what: str) -> str:
    """`value` (a path or a string) as the engine takes it: UTF-8. A file name of bytes that are
    not UTF-8 (a command line brings them as surrogate escapes) is RunDirError, not a
    UnicodeEncodeError from the bindings."""
    text = os.fspath(value) if isinstance(value, os.PathLike) else value
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise RunDirError(f"{what} {text!r}: not UTF-8; the engine reads only UTF-8 file names and values") from None
    return text


def read_ply(path: Path, columns: dict[str, str] | None = None) -> dict:
    """The vertex columns (numpy arrays) of a binary little-endian PLY point frame written by
    froth, checked: the header is PLY with one vertex element, the data is exactly as long as
    the header says, and the columns froth writes (`columns`; by default those of the frame's
    kind, from its name: `liquid_` or `bubbles_`) are there with the right types and hold
    finite values (bubble radii positive, `dry` 0 or 1)."""
    import numpy as np  # here, not at import: the command line catches RunDirError from this module

    path = Path(path)
    if columns is None:
        columns = FRAME_KINDS.get(path.name.split("_")[0], {})
    data = _read_bytes(path)
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise RunDirError(f"{path}: not a PLY file" + (" (empty)" if not data else ""))
    try:
        header = data[:end].decode("ascii").splitlines()
    except UnicodeDecodeError:
        raise RunDirError(f"{path}: its PLY header is not ASCII text") from None
    if "format binary_little_endian 1.0" not in header:
        raise RunDirError(f"{path}: only binary little-endian PLY is read (froth writes it)")
    n, fields, element = None, [], None
    for line in header[1:]:
        parts = line.split()
        if not parts or parts[0] in ("comment", "obj_info", "format"):
            continue
        if parts[0] == "element":
            if len(parts) != 3 or parts[1] != "vertex" or element is not None:
                raise RunDirError(f"{path}: element '{' '.join(parts[1:2])}': froth's point frames have one element, 'vertex'")
            element = parts[1]
            if not re.fullmatch(r"\d{1,12}", parts[2]):
                raise RunDirError(f"{path}: '{line.strip()}': the vertex count must be a whole number of 0 or more")
            n = int(parts[2])
        elif parts[0] == "property":
            if element is None:
                raise RunDirError(f"{path}: a property before 'element vertex'")
            if len(parts) != 3:
                raise RunDirError(f"{path}: '{line.strip()}': froth's point frames have only scalar properties")
            if parts[1] not in _PLY_TYPES:
                raise RunDirError(f"{path}: property type '{parts[1]}' is not a PLY scalar type")
            if any(parts[2] == f for f, _, _ in fields):
                raise RunDirError(f"{path}: two properties '{parts[2]}'")
            fields.append((parts[2], _PLY_TYPES[parts[1]], parts[1]))
        else:
            raise RunDirError(f"{path}: '{line.strip()[:60]}' is not a PLY header line")
    if n is None:
        raise RunDirError(f"{path}: no 'element vertex' in its header")
    types = {name: t for name, _, t in fields}
    for name, kind in columns.items():
        if name not in types:
            raise RunDirError(f"{path}: no property '{name}' (froth's {path.name.split('_')[0]} frames have {', '.join(columns)})")
        is_float = types[name] in ("float", "float32", "double", "float64")
        if is_float != (kind == "f"):
            want = "a float" if kind == "f" else "an integer"
            raise RunDirError(f"{path}: property {name}: {types[name]}, froth writes {want}")
    dtype = np.dtype([(name, t) for name, t, _ in fields])
    body = len(data) - end - len(b"end_header\n")
    need = n * dtype.itemsize
    if body < need:
        raise RunDirError(f"{path}: shorter than its header says ({n} vertices of {dtype.itemsize} bytes): a truncated file")
    if body > need:
        raise RunDirError(f"{path}: {body - need} bytes after its {n} vertices: the header's vertex count does not match the data")
    arr = np.frombuffer(data, dtype=dtype, count=n, offset=end + len(b"end_header\n"))
    cols = {name: arr[name] for name, _, _ in fields}
    for name, kind in columns.items():
        v = cols[name]
        if kind == "f":
            bad = ~np.isfinite(v)
            if bad.any():
                i = int(np.argmax(bad))
                more = int(bad.sum()) - 1
                raise RunDirError(f"{path}: {name}: not finite ({v[i]}) at vertex {i}" + (f" and {more} more" if more else ""))
    if "radius" in columns and len(cols["radius"]) and not (cols["radius"] > 0).all():
        i = int(np.argmin(cols["radius"]))
        raise RunDirError(f"{path}: radius: {float(cols['radius'][i]):.6g} m at vertex {i}; bubble radii are positive")
    if "dry" in columns and len(cols["dry"]) and not np.isin(cols["dry"], (0, 1)).all():
        i = int(np.argmax(~np.isin(cols["dry"], (0, 1))))
        raise RunDirError(f"{path}: dry: {int(cols['dry'][i])} at vertex {i}; allowed 0 (wet) or 1 (dry)")
    return cols


def positions(cols: dict):
    """The (n, 3) float64 positions of a frame's columns."""
    import numpy as np

    return np.stack([cols["x"], cols["y"], cols["z"]], axis=1).astype(np.float64) if len(cols["x"]) else np.zeros((0, 3))


def solid_stems(run_dir: Path) -> set[str]:
    """The file stems (`solid_NAME`) of the solids of the run whose scene.toml is in `run_dir`;
    none where there is no readable one."""
    from froth.solids import run_solids

    try:
        return {s.stem for s in run_solids(read_scene_toml(run_dir))}
    except RunDirError:
        return set()


def solid_file(name: str, stems: set[str]) -> tuple[str, int | None] | None:
    """(stem, frame) when `name` is a file froth writes for a solid of `stems`: its mesh at rest
    or its index (frame None) or its mesh of a frame; else None."""
    for stem in stems:
        rest = name[len(stem):] if name.startswith(stem) else ""
        if rest in (".ply", ".vtu", ".pvd"):
            return stem, None
        m = re.fullmatch(r"_(\d{5,})\.(ply|vtu)", rest)
        if m:
            return stem, int(m.group(1))
    return None


def read_scene_toml(run_dir: Path) -> dict:
    """The run's resolved scene.toml as a table (tomllib), or RunDirError naming it."""
    import tomllib

    path = Path(run_dir) / "scene.toml"
    if not path.exists():
        raise RunDirError(f"{run_dir}: no scene.toml (is it a froth run directory? `froth run` writes one)")
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except IsADirectoryError:
        raise RunDirError(f"{path}: a directory, not the run's scene file") from None
    except OSError as e:
        raise RunDirError(f"{path}: cannot be read ({e.strerror or e})") from None
    except ValueError as e:  # TOMLDecodeError, or bytes that are not UTF-8
        raise RunDirError(f"{path}: not a TOML scene file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None


def particle_radius(run_dir: Path) -> float:
    """The liquid's particle radius [m] from the run's resolved scene.toml."""
    path = Path(run_dir) / "scene.toml"
    d = read_scene_toml(run_dir)
    liquid = d.get("liquid")
    r = liquid.get("particle_radius") if isinstance(liquid, dict) else None
    if isinstance(r, bool) or not isinstance(r, (int, float)):
        raise RunDirError(f"{path}: liquid.particle_radius: {r!r}; the resolved scene holds a number of metres")
    if not (math.isfinite(r) and r > 0):
        raise RunDirError(f"{path}: liquid.particle_radius: {r!r}; allowed a positive number of metres")
    return float(r)


def has_bubbles(run_dir: Path) -> bool:
    """Whether the run's scene simulates bubbles (a [bubbles] table, enabled)."""
    b = read_scene_toml(run_dir).get("bubbles")
    return isinstance(b, dict) and b.get("enabled", True) is not False


def frame_numbers(run_dir: Path, kind: str = "liquid", ext: str = "ply") -> list[int]:
    """The numbers of a run's frames of `kind` (liquid_NNNNN.ply), in order. A name froth does
    not write (liquid_1x.ply) is not a frame."""
    out = []
    for p in Path(run_dir).glob(f"{kind}_*.{ext}"):
        m = FRAME_RE.fullmatch(p.name)
        if m and m.group(1) == kind:
            out.append(int(m.group(2)))
    return sorted(out)


def run_scene(run_dir: Path):
    """The run's resolved scene (`scene.toml`), loaded and checked by the engine."""
    from froth import _froth

    path = Path(run_dir) / "scene.toml"
    engine_text(path, "the run's scene")
    d = read_scene_toml(run_dir)
    # `froth run` writes the resolved scene, every table filled in: one without them is not it.
    missing = [t for t in ("simulation", "liquid") if not isinstance(d.get(t), dict)]
    if missing:
        raise RunDirError(f"{path}: no [{missing[0]}] table: not the resolved scene `froth run` writes")
    return _froth.load_scene(str(path))


def read_stats(run_dir: Path) -> dict:
    """The columns of the run's stats.csv as float arrays, in the file's order; checked: a header,
    at least one row, every row as long as the header, every value a number (`nan` or empty
    where a value is undefined), `frame` whole numbers of 0 or more and `time` finite."""
    import csv

    import numpy as np

    path = Path(run_dir) / "stats.csv"
    if not path.exists():
        raise RunDirError(f"{run_dir}: no stats.csv (is it a froth run directory? `froth run` writes one)")
    try:
        with path.open(newline="", encoding="utf-8") as f:
            table = list(csv.reader(f))
    except IsADirectoryError:
        raise RunDirError(f"{path}: a directory, not the run's statistics") from None
    except OSError as e:
        raise RunDirError(f"{path}: cannot be read ({e.strerror or e})") from None
    except (UnicodeDecodeError, csv.Error) as e:
        raise RunDirError(f"{path}: not froth's CSV statistics ({str(e).splitlines()[0][:120]})") from None
    if not table or not any(table[0]):
        raise RunDirError(f"{path}: no header")
    header, rows = table[0], table[1:]
    for col in ("frame", "time"):
        if col not in header:
            raise RunDirError(f"{path}: no column '{col}' in its header")
    if len(set(header)) != len(header):
        raise RunDirError(f"{path}: a column named twice in its header")
    if not rows:
        raise RunDirError(f"{path}: no rows")
    values = np.empty((len(rows), len(header)))
    for i, row in enumerate(rows, start=1):
        if len(row) != len(header):
            raise RunDirError(f"{path}: row {i} (line {i + 1}) has {len(row)} values, the header {len(header)}")
        for j, v in enumerate(row):
            s = v.strip()
            try:
                values[i - 1, j] = float(s) if s not in ("", "nan") else math.nan
            except ValueError:
                raise RunDirError(f"{path}: row {i} (line {i + 1}), {header[j]}: '{v[:40]}' is not a number") from None
    out = {name: values[:, j] for j, name in enumerate(header)}
    frame, time = out["frame"], out["time"]
    bad = ~(np.isfinite(frame) & (frame >= 0) & (frame < 1e9) & (frame == np.round(frame)))
    if bad.any():
        i = int(np.argmax(bad))
        raise RunDirError(f"{path}: row {i + 1} (line {i + 2}), frame: {rows[i][header.index('frame')]!r}; allowed a frame number 0 to 999999999")
    bad = ~np.isfinite(time)
    if bad.any():
        i = int(np.argmax(bad))
        raise RunDirError(f"{path}: row {i + 1} (line {i + 2}), time: {rows[i][header.index('time')]!r}; allowed a finite number of seconds")
    return out


def up_to_date(made, sources) -> bool:
    """Whether every file of `made` exists and was written since the newest of `sources` that
    exist: a frame written again (a run simulated again, frames copied in) makes what was made
    from it, a surface mesh or a render, stale."""
    newest = 0.0
    for p in sources:
        try:
            newest = max(newest, os.stat(p).st_mtime)
        except OSError:
            pass
    try:
        return all(os.stat(p).st_mtime >= newest for p in made)
    except OSError:
        return False


def write_atomic(path: Path, data: bytes) -> None:
    """Writes `data` to `path` through `.NAME.partial` in the same folder, synced and renamed
    into place, so `path` is either the old file or the whole new one. On failure the temporary
    file is removed and the OSError says which file could not be written and why."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:  # a full disk, or Ctrl-C: no temporary file is left behind
        try:
            tmp.unlink()
        except OSError:
            pass
        if isinstance(e, OSError):
            raise OSError(e.errno, f"cannot write {path}: {e.strerror or e}") from None
        raise


# ---------------------------------------------------------------------------------------------
# A new run's directory


def dir_name(name: str) -> str:
    """`name` as one safe path component: letters, digits and `-_.+` kept, every run of other
    characters (`/`, `\\`, spaces, control characters, NUL) one `_`, no leading dots or `_`
    (so never `.`, `..` or a hidden folder), at most 100 bytes of UTF-8. May be empty."""
    s = unicodedata.normalize("NFC", name)
    s = re.sub(r"_+", "_", "".join(c if (c.isalnum() or c in "-_.+") else "_" for c in s))
    s = s.lstrip("._").rstrip("_")
    b = s.encode("utf-8")[:100]
    return b.decode("utf-8", "ignore").rstrip("._") if len(b) == 100 else s


def default_run_dir(name: str, fallback: str, preview: bool) -> Path:
    """`out/NAME` (`out/NAME-preview` with `preview`) for a scene `name` (or `fallback`, the scene
    file's stem, where the name gives nothing; else `scene`), made a single safe path component
    (`dir_name`); says so on stderr when the name had to change."""
    safe = dir_name(name) or dir_name(fallback) or "scene"
    d = Path("out") / (safe + ("-preview" if preview else ""))
    if name and safe != name:
        print(f"froth: the scene name {name!r} is not a folder name; its run directory is {d}", file=sys.stderr)
    return d


def _derived(run_dir: Path) -> list[Path]:
    """Every file in `run_dir` that froth derives from a run, by name: frames, indexes and
    statistics, surfaces, renders (`render/`, `render-*/`), plots, videos and temporary files
    of atomic writes. Never any other file."""
    out = []
    stems = solid_stems(run_dir)  # the earlier run's solids
    for p in run_dir.iterdir():
        n = p.name
        if p.is_dir() and not p.is_symlink():
            if n == "render" or n.startswith("render-"):
                for f in [p / "settings.json", p / ".settings.json.partial"]:
                    out += [f] if f.is_file() else []
                for layer in RENDER_LAYERS:
                    d = p / layer
                    if d.is_dir() and not d.is_symlink():
                        out += [f for f in d.iterdir() if f.is_file() and (re.fullmatch(r"\d+\.png", f.name) or PARTIAL_RE.fullmatch(f.name))]
            elif n == "plots":
                out += [f for f in p.iterdir() if f.is_file() and (f.name in PLOT_NAMES or PARTIAL_RE.fullmatch(f.name))]
        elif (FRAME_RE.fullmatch(n) or SURFACE_RE.fullmatch(n) or solid_file(n, stems) or n in RUN_FILES
              or VIDEO_RE.fullmatch(n) or PARTIAL_RE.fullmatch(n)):
            out.append(p)
    return out


# The file a run holds locked while it writes its directory (`hold_run_dir`).
HOLD_NAME = ".froth-run.lock"
# Run directories this process holds, by resolved path: their open lock files.
_HELD: dict[Path, object] = {}


def hold_run_dir(run_dir: Path) -> None:
    """Takes the run directory for this process until `release_run_dir`: an exclusive lock
    (flock) on its HOLD_NAME file, which the system drops when the process ends, killed or not.
    A second `froth run --out` or `--resume` into a directory a live run writes would empty it
    or cut its frames under it; it is refused instead, naming the process that holds it. Again
    in the process that holds it, it is a no-op. Where the filesystem has no locks (some network
    mounts), the run goes on unguarded, saying so."""
    key = run_dir.resolve()
    if key in _HELD:
        return
    import fcntl

    path = run_dir / HOLD_NAME
    try:
        f = open(path, "a+", encoding="ascii", errors="replace")
    except OSError as e:
        raise OSError(e.errno, f"cannot open {path}, the run directory's lock: {e.strerror or e}") from None
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.seek(0)
        who = f.read(32).strip()
        f.close()
        by = f"process {who}" if who.isdigit() else "another process"
        raise RunDirError(f"{run_dir}: in use by a froth run ({by} holds {HOLD_NAME} there); wait for it to end, "
                          f"stop it, or write to another --out") from None
    except OSError as e:
        print(f"froth: warning: {path}: cannot be locked ({e.strerror or e}); nothing stops a second run "
              f"from writing {run_dir} while this one does", file=sys.stderr)
    f.seek(0)
    f.truncate()
    f.write(f"{os.getpid()}\n")
    f.flush()
    _HELD[key] = f


def release_run_dir(run_dir: Path) -> None:
    """Gives back what `hold_run_dir` took (its lock file stays, unlocked)."""
    f = _HELD.pop(run_dir.resolve(), None)
    if f is not None:
        f.close()


def prepare_run_dir(out: str | os.PathLike | None, name: str, fallback: str, preview: bool) -> Path:
    """The directory a new run writes: `out`, or the default `out/NAME[-preview]`
    (`default_run_dir`); made if missing, held for this process (`hold_run_dir`; the run
    releases it when it ends), and emptied of everything froth derived from an earlier run in
    it (`_derived`, and a `checkpoints/` folder where the directory holds an earlier run's
    scene.toml), saying so on stderr. Other files are left alone."""
    if out is not None and os.fspath(out) == "":
        raise RunDirError("--out '': an empty path; give a directory, or leave --out out for out/NAME")
    run_dir = Path(out) if out is not None else default_run_dir(name, fallback, preview)
    engine_text(run_dir, "the run directory")  # the engine writes the frames there
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OSError(f"cannot make the run directory {run_dir}: a file of that name is in the way") from None
    except OSError as e:
        raise OSError(e.errno, f"cannot make the run directory {run_dir}: {e.strerror or e}") from None
    hold_run_dir(run_dir)  # before anything of an earlier run goes: it may still be writing
    old = _derived(run_dir)
    stems = solid_stems(run_dir)
    checkpoints = run_dir / "checkpoints"
    earlier = (run_dir / "scene.toml").is_file() and checkpoints.is_dir() and not checkpoints.is_symlink()
    kinds = []
    for what, test in [("frame files", lambda p: FRAME_RE.fullmatch(p.name) or p.name in RUN_FILES),
                       ("surfaces", lambda p: SURFACE_RE.fullmatch(p.name)),
                       ("solid meshes", lambda p: p.parent == run_dir and solid_file(p.name, stems)),
                       ("renders", lambda p: p.parent != run_dir and p.parent.name != "plots"),
                       ("plots", lambda p: p.parent.name == "plots" and p.parent.parent == run_dir),
                       ("videos", lambda p: VIDEO_RE.fullmatch(p.name)),
                       ("unfinished writes", lambda p: p.parent == run_dir and PARTIAL_RE.fullmatch(p.name))]:
        k = sum(1 for p in old if test(p))
        if k:
            kinds.append(f"{k} {what}")
    try:
        for p in old:
            p.unlink()
        # Their folders go too where nothing else is left in them (a user's file keeps one).
        for d in run_dir.iterdir():
            if d.is_dir() and not d.is_symlink() and (d.name in ("render", "plots") or d.name.startswith("render-")):
                for sub in [*(d / l for l in RENDER_LAYERS), d]:
                    try:
                        sub.rmdir()
                    except OSError:
                        pass
        if earlier:
            shutil.rmtree(checkpoints)
            kinds.append("checkpoints/")
    except OSError as e:
        raise OSError(e.errno, f"cannot remove {e.filename or run_dir}, an output of an earlier run: {e.strerror or e}") from None
    if kinds:
        print(f"froth: {run_dir}: removed the outputs of an earlier run ({', '.join(kinds)})", file=sys.stderr)
    return run_dir


def keep_whole_frames(run_dir: Path) -> str:
    """After a run stopped while writing a frame (a disk full, a second Ctrl-C): removes the
    frame files that stats.csv has no row for and unfinished temporary files, and lists in the
    .pvd indexes only frames that are there, so every frame left is whole and stats.csv matches
    them. Returns what it did, in words (empty: nothing to do)."""
    import xml.etree.ElementTree as ET

    from froth import _froth

    run_dir = Path(run_dir)
    removed = [p for p in run_dir.iterdir() if PARTIAL_RE.fullmatch(p.name) and p.is_file()]
    try:
        rows = set(int(k) for k in read_stats(run_dir)["frame"]) if (run_dir / "stats.csv").exists() else set()
    except RunDirError:
        return ""  # stats.csv is written atomically: this is not ours to mend
    stems = solid_stems(run_dir)
    for p in run_dir.iterdir():
        m = FRAME_RE.fullmatch(p.name)
        solid = solid_file(p.name, stems)
        k = int(m.group(2)) if m else solid[1] if solid else None
        if k is not None and k not in rows and p.is_file():
            removed.append(p)
    for p in removed:
        p.unlink(missing_ok=True)
    for name in ["liquid.pvd", "bubbles.pvd", *sorted(f"{stem}.pvd" for stem in stems)]:
        pvd = run_dir / name
        if not pvd.is_file():
            continue
        try:
            sets = ET.parse(pvd).getroot().iter("DataSet")
            entries = [(float(e.get("timestep", "nan")), e.get("file", "")) for e in sets]
        except (ET.ParseError, ValueError, OSError):
            continue
        # One entry a frame; a solid at rest has its one file at every frame's time.
        keep = [(t, f) for i, (t, f) in enumerate(entries) if (run_dir / f).is_file() and (i in rows or name[:6] != "solid_")]
        if len(keep) != len(entries):
            if keep:
                _froth.write_pvd(str(pvd), keep)
            else:
                pvd.unlink()
    if not removed:
        return ""
    last = max(rows) if rows else None
    kept = f"frames 0 to {last}, as stats.csv lists them" if last is not None else "no frame"
    return f"{run_dir}: kept {kept}; removed {len(removed)} unfinished files ({', '.join(sorted(p.name for p in removed)[:4])}{', ...' if len(removed) > 4 else ''})"
