"""``froth wedge SCENE --vary NAME=V1,V2 ...``: the variants of one shot side by side, run on a
Dask distributed cluster (a local one by default, or any scheduler's address).

The cross product of the variations is validated whole before anything is submitted (every
variant's scene checked by the engine, as `froth run --set` checks one). Each variant is one
Dask task that runs the scene into its own run directory, DIR/<name from its values>, exactly
as `froth run` would (same frames, byte for byte: results do not depend on the threads).
A variant that fails or diverges is reported with its error and exit reason; the others go
on. Running the same wedge again keeps what finished (each finished variant holds
`wedge.json`), resumes from its checkpoint a variant that was interrupted, and runs again one
that failed. At the end:

- DIR/wedge.csv: a row per variant: its parameters, status, the bubbles created, the head's
  height at the end, the gas released to the air, its simulated time and wall time, its error;
- DIR/contact_sheet.png: the variants' last composites (with `render`) or their bubble plots,
  labelled with their values;
- DIR/wedge_<figure>.png: each summary figure against each varied parameter.

Workers need froth installed and the output directory on a shared filesystem; with `gather`,
each variant's files come back to DIR through Dask instead (docs/cluster.md).
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import re
import sys
import time
import traceback
from pathlib import Path

from froth.errors import ArgumentError, FrothError, ParameterError, SceneError, SimulationError

RESULT = "wedge.json"
FIGURES = ("bubbles_created", "head_height", "gas_released", "wall_s")
COLUMNS = ("variant", "status", "bubbles_created", "head_height", "gas_released", "sim_time", "wall_s", "error")


class WedgeError(FrothError, ValueError):
    """A wedge that cannot be set up: a bad --vary, no variation, a scheduler that cannot be
    reached (the message says which)."""


def split_values(text: str) -> list[str]:
    """`V1,V2,...` split at the commas outside brackets ("[0,0,1],[0,1,0]" is two vectors)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    return out


def parse_vary(spec: str) -> tuple[str, list[str]]:
    """`--vary NAME=V1,V2,...` as (name, values); WedgeError saying what is wrong."""
    name, eq, values = spec.partition("=")
    name = name.strip()
    if not eq or not name:
        raise WedgeError(f"--vary '{spec}': give NAME=V1,V2,... (e.g. bubbles.restitution=0.3,0.5)")
    vals = split_values(values)
    if any(not v for v in vals):
        raise WedgeError(f"--vary '{spec}': an empty value; give values separated by commas")
    if len(set(vals)) != len(vals):
        raise WedgeError(f"--vary '{spec}': a value twice")
    return name, vals


def _label(value: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]+", "", value.replace(" ", "")) or "x"


def variant_name(values: dict[str, object]) -> str:
    """A run directory's name from a variant's values: the last part of each dotted name and
    its value (SI, as resolved), e.g. `restitution-0.3_particle_radius-0.003`."""
    parts = []
    for name, value in values.items():
        short = re.sub(r"\[(\d+)\]", r"\1", name.rsplit(".", 1)[-1])
        text = f"{value:g}" if isinstance(value, float) else "-".join(map(str, value)) if isinstance(value, list) else str(value)
        parts.append(f"{_label(short)}-{_label(text)}")
    return "_".join(parts)


def variants(vary: dict[str, list]) -> list[dict[str, str]]:
    """The cross product of `vary` (name -> values; Python values or their text) as a list of
    {name: value text}, in the order of the names and values given."""
    from froth.api import _toml_value

    names = list(vary)
    texts = [[_toml_value(v) for v in vary[n]] for n in names]
    return [dict(zip(names, combo)) for combo in itertools.product(*texts)]


def check(scene: str | os.PathLike, todo: list[dict[str, str]], sets: list[tuple[str, str]], preview: bool,
          until: float | None) -> list[dict[str, object]]:
    """Every variant's scene checked by the engine before anything is submitted; ParameterError
    naming the first variant refused and why. Returns each variant's values as the engine
    resolved them (SI units: "3 mm" is 0.003), which name the variants."""
    from froth import _froth
    from froth.api import Scene
    from froth.scenes_index import scene_path

    path = scene_path(scene)
    resolved = []
    for v in todo:
        over = list(sets) + list(v.items())
        if until is not None:
            over.append(("simulation.end_time", repr(float(until))))
        try:
            sc = _froth.load_scene(path, over, preview)
        except SceneError as e:
            raise ParameterError(f"variant {variant_name(v)} ({', '.join(f'{k}={x}' for k, x in v.items())}): "
                                 f"{str(e).rstrip()}", e.file, e.problems) from None
        table = Scene._resolved(sc, path)
        resolved.append({k: _or(lambda: table.get(k), x) for k, x in v.items()})
    return resolved


def _or(get, fallback):
    try:
        return get()
    except FrothError:
        return fallback


def _summary(run_dir: Path) -> dict:
    """The wedge's figures of a finished run, from its stats.csv's last row."""
    from froth.frames import read_stats

    st = read_stats(run_dir)

    def num(k: str) -> float | None:
        """A figure of the last row; None (JSON null, an empty CSV cell) where the run has none
        or it is not finite: a scene without [bubbles] has no bubble columns."""
        v = float(st[k][-1]) if k in st else math.nan
        return v if math.isfinite(v) else None

    created = sum(num(k) or 0.0 for k in ("n_nucleated", "n_entrained", "n_sourced"))
    # The head as `froth measure` finds it, its foam layer: stats.csv's head_bottom and head_top
    # span every dry bubble (the first and last percentile), a splash and foam on the glass's
    # floor included; early in a pour that read 179 mm, over the rim. No head without dry
    # bubbles (0); none known without bubble frames (None: no [bubbles], or no "ply" output).
    from froth.frames import frame_numbers
    from froth.reproduction import final_head

    height: float | None = None
    if frame_numbers(run_dir, "bubbles"):
        bottom, top = final_head(run_dir)
        height = top - bottom if math.isfinite(top) and math.isfinite(bottom) else 0.0
    return {"bubbles_created": int(created),
            "head_height": height,
            "gas_released": num("gas_released"), "sim_time": num("time"), "wall_s": num("wall_s")}


def run_variant(task: dict) -> dict:
    """One variant, on a worker: runs (or resumes) the scene into task["dir"] and returns its
    row: status "done" with its figures, or "failed" / "diverged" with the error. Never
    raises: a failure is a result."""
    import shutil
    import tempfile

    from froth.run import resume, run

    out = Path(task["dir"])
    scratch = None
    if task.get("gather"):  # no shared filesystem: run in the worker's own scratch, send the files
        scratch = Path(tempfile.mkdtemp(prefix="froth-wedge-"))
        out = scratch / out.name
    row = {"variant": out.name, **task["values"], "status": "failed", "error": ""}
    t0 = time.perf_counter()
    try:
        if (out / "checkpoints").is_dir() and any((out / "checkpoints").glob("*.ckpt")) and (out / "scene.toml").is_file():
            res = resume(out, threads=task["threads"], progress=False)
        else:
            res = run(task["scene"], out=out, preview=task["preview"], until=task["until"], threads=task["threads"],
                      seed=task["seed"], sets=task["sets"], progress=False)
        if res.interrupted:
            row.update(status="interrupted", error="stopped before its end")
        else:
            row.update(status="done", **_summary(out))
            if task["render"]:
                _render_last(out)
    except SimulationError as e:
        row.update(status="diverged", error=str(e).strip().splitlines()[0][:500])
    except (FrothError, OSError, ValueError) as e:
        row.update(status="failed", error=f"{type(e).__name__}: {str(e).strip().splitlines()[0][:500]}")
    except Exception as e:  # a worker's own failure is reported, not lost in a traceback
        row.update(status="failed", error=f"{type(e).__name__}: {e}; {traceback.format_exc(limit=2)[-300:]}")
    row.setdefault("wall_s", time.perf_counter() - t0)
    if row["status"] == "done":
        from froth.frames import write_atomic

        write_atomic(out / RESULT, (json.dumps(row, indent=1, allow_nan=False, default=str) + "\n").encode())
    if scratch is not None:
        row["files"] = {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
        shutil.rmtree(scratch, ignore_errors=True)
    return row


def _render_last(run_dir: Path) -> None:
    from froth.frames import frame_numbers
    from froth.render import render

    last = frame_numbers(run_dir, "liquid", "ply")[-1]
    render(run_dir, layers="composite", preview=True, frames=str(last), progress=False)


def _client(client, scheduler: str | None, workers: int | None, threads_per_worker: int):
    """The Dask client to use and whether froth started (and so closes) its cluster."""
    if client is not None:
        return client, None
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise WedgeError("froth wedge needs the cluster extra: pip install 'froth[cluster]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as e:
            raise WedgeError(f"--scheduler {scheduler}: cannot reach the Dask scheduler there ({e})") from None
    cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=threads_per_worker, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    return Client(cluster), cluster


def wedge(scene: str | os.PathLike, vary: dict[str, list], out: str | os.PathLike, preview: bool = False,
          until: float | None = None, sets: list[tuple[str, str]] | dict | None = None, seed: int | None = None,
          client=None, scheduler: str | None = None, workers: int | None = None, threads_per_run: int | None = None,
          render: bool = False, gather: bool = False, progress: bool = True, timeout: float | None = None):
    """Runs the cross product of `vary` ({dotted name: [values]}) of `scene` on a Dask cluster
    (`client`, or one at `scheduler`, or a LocalCluster of `workers` processes), each variant
    into OUT/<its name>, with `sets` fixed for all; `gather`: each variant runs in its worker's
    own scratch folder and its files come back through Dask; `timeout` [s]: the sweep's limit
    (TimeoutError past it; what finished is kept). Returns the table of wedge.csv: a pandas
    DataFrame where pandas is installed, else a list of dicts. The module's doc says what is
    written and how a re-run resumes."""
    if not vary:
        raise WedgeError("give at least one --vary NAME=V1,V2,...")
    from froth.api import _toml_value

    fixed = list(sets.items()) if isinstance(sets, dict) else list(sets or [])
    fixed = [(k, v if isinstance(v, str) else _toml_value(v)) for k, v in fixed]
    clash = sorted(set(vary) & {k for k, _ in fixed})
    if clash:
        raise WedgeError(f"{clash[0]}: both varied and set; give it once")
    if until is not None and not (isinstance(until, (int, float)) and 0 < until <= 1e6):
        raise ArgumentError(f"until: {until!r}: allowed (0, 1e6] s")
    todo = variants(vary)
    resolved = check(scene, todo, fixed, preview, until)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = [variant_name(v) for v in resolved]
    if len(set(names)) != len(names):  # values that differ only in characters a name drops
        names = [f"{k:03d}_{n}" for k, n in enumerate(names)]
    from froth.scenes_index import scene_path

    path = str(scene_path(scene).resolve())
    cores = os.cpu_count() or 1
    n_workers = workers or (1 if client is None and not scheduler else None)
    per_run = threads_per_run or max(1, cores // (n_workers or 1))
    rows: dict[str, dict] = {}
    tasks = []
    for name, v in zip(names, todo):
        d = out / name
        done = d / RESULT
        if done.is_file():
            try:
                rows[name] = json.loads(done.read_text())
                continue
            except (OSError, ValueError):
                pass  # a damaged record: run it again
        tasks.append({"dir": str(d.resolve()), "values": v, "scene": path, "preview": preview, "until": until,
                      "threads": per_run, "seed": seed, "sets": fixed + list(v.items()), "render": render,
                      "gather": gather})
    if tasks:
        cl, cluster = _client(client, scheduler, n_workers, 1)
        try:
            _submit(cl, tasks, rows, out, progress, len(todo) - len(tasks), timeout)
        finally:
            if cluster is not None:
                cl.close()
                cluster.close()
    table = [rows[n] for n in names]
    _write_outputs(out, table, list(vary), render)
    try:
        import pandas

        return pandas.DataFrame(table)
    except ImportError:
        return table


def _submit(client, tasks: list[dict], rows: dict, out: Path, progress: bool, kept: int, timeout: float | None) -> None:
    from distributed import as_completed

    futures = {client.submit(run_variant, t, key=f"froth-{Path(t['dir']).name}-{time.time_ns()}", pure=False): t
               for t in tasks}
    total = len(tasks) + kept
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=kept, unit="variant", file=sys.stderr, desc="wedge")
    failed = 0
    for fut in as_completed(futures, timeout=timeout):
        t = futures[fut]
        name = Path(t["dir"]).name
        try:
            row = fut.result()
        except Exception as e:  # the worker died (killed, out of memory): the task's own report is lost
            row = {"variant": name, **t["values"], "status": "failed", "error": f"{type(e).__name__}: {e}"}
        files = row.pop("files", None)
        if files:
            from froth.frames import write_atomic

            for rel, data in files.items():
                (out / name / rel).parent.mkdir(parents=True, exist_ok=True)
                write_atomic(out / name / rel, data)
        rows[name] = row
        failed += row["status"] != "done"
        if bar is not None:
            running = min(len(futures) - (bar.n - kept) - 1, sum(len(v) for v in client.processing().values()))
            bar.set_postfix_str(f"{failed} failed, {max(running, 0)} running", refresh=False)
            bar.update(1)
        if row["status"] != "done":
            print(f"froth: wedge: {name}: {row['status']}: {row['error']}", file=sys.stderr)
    if bar is not None:
        bar.close()


def _write_outputs(out: Path, table: list[dict], varied: list[str], render: bool) -> None:
    from froth.frames import write_atomic

    cols = ["variant", *varied, *COLUMNS[1:]]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in table:
        w.writerow({k: r.get(k, "") for k in cols})
    write_atomic(out / "wedge.csv", buf.getvalue().encode())
    _sheet(out, table, varied, render)
    _figure_plots(out, table, varied)


def _sheet(out: Path, table: list[dict], varied: list[str], render: bool) -> None:
    from froth.sheet import contact_sheet

    images, labels = [], []
    for r in table:
        d = out / r["variant"]
        label = ", ".join(f"{k.rsplit('.', 1)[-1]} {r.get(k)}" for k in varied)
        if r["status"] != "done":
            label += f" ({r['status']})"
        img = None
        if render:
            comps = sorted((d / "render" / "composite").glob("*.png"))
            img = comps[-1] if comps else None
        if img is None and r["status"] == "done":
            try:
                from froth.plot import plot

                plots = plot(d)
                img = next((p for p in plots if p.name == "bubbles.png"), plots[0] if plots else None)
            except (FrothError, OSError, ValueError):
                img = None
        if img is not None:
            images.append(img)
            labels.append(label)
    if images:
        contact_sheet(images, labels, out / "contact_sheet.png", columns=min(4, len(images)), width=320)


def _figure_plots(out: Path, table: list[dict], varied: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from froth.plot import save_png

    done = [r for r in table if r["status"] == "done"]
    units = {"bubbles_created": "", "head_height": " [m]", "gas_released": " [m^3 at 1 atm]", "wall_s": " [s]"}
    for fig_name in FIGURES:
        fig, axes = plt.subplots(1, len(varied), figsize=(4.2 * len(varied), 3.2), squeeze=False)
        for ax, name in zip(axes[0], varied):
            xs = [r.get(name) for r in done]
            ys = [math.nan if r.get(fig_name) is None else float(r[fig_name]) for r in done]
            try:
                xv = [float(x) for x in xs]
                ax.plot(xv, ys, "o")
            except (TypeError, ValueError):  # values with units or names: in the order given
                order = list(dict.fromkeys(xs))
                ax.plot([order.index(x) for x in xs], ys, "o")
                ax.set_xticks(range(len(order)), order, rotation=20)
            ax.set_xlabel(name)
            ax.set_ylabel(fig_name.replace("_", " ") + units[fig_name])
            ax.grid(alpha=0.3)
        fig.tight_layout()
        save_png(fig, out / f"wedge_{fig_name}.png")
        plt.close(fig)
