"""DEM peer for froth's bubble contact integrator: LAMMPS with a linear normal spring-dashpot.

``run_lammps`` runs LAMMPS (PyPI ``lammps[mpi]``, in this process through its Python module)
on a given set of spheres in a closed box and reports particle-steps per second, so froth's
bubble contacts and a mainstream DEM code can be timed side by side in one process run.

Contact law
-----------
froth's dry bubble contact is a linear spring-dashpot on the normal overlap only,
``F_n = k * overlap - C * v_n`` (``v_n`` the normal relative velocity, positive while the
spheres separate, so the dashpot resists approach and separation alike). It maps onto LAMMPS's
classic granular ``pair_style gran/hooke/history`` (or ``gran/hooke``) as follows:

* ``Kn = stiffness`` [N/m]: with ``units si`` LAMMPS's hooke ``Kn`` is force/distance, the
  same spring.
* ``gamma_n = damping / m_eff`` [1/s] with ``m_eff = mean(mass) / 2``: LAMMPS's normal
  damping is ``meff_ij * gamma_n * v_n`` with ``meff_ij = m_i m_j / (m_i + m_j)``, i.e. it is
  given per unit effective mass. For equal spheres (the benchmark case) the pair dashpot is
  then exactly ``C``; for unequal masses it is ``C * meff_ij / m_eff``.
* Walls: ``fix wall/gran`` takes the atom's own mass as the effective mass (the wall is
  infinitely heavy), so the walls get their own ``gamma_n = damping / mean(mass)``, which
  makes the wall dashpot ``C`` too: one force law, ``k * overlap - C * v_n``, for every
  contact of a monodisperse set. (froth itself picks the wall dashpot from the same
  damping *ratio* with ``m* = m_i``, i.e. ``sqrt(2) * C``; this only changes how fast
  wall contacts settle, not the cost.)
* No tangential force: ``Kt = 0``, ``gamma_t = 0``, ``xmu = 0``, ``dampflag = 0``. LAMMPS
  accepts an explicit 0 for all of them (its check is ``>= 0``); ``NULL`` would *not* mean
  "none" (``Kt NULL`` is ``2/7 Kn`` and ``gamma_t NULL`` is ``gamma_n / 2``), so zeros are
  written out. With ``xmu = 0`` the Coulomb cap ``xmu * |F_n|`` is zero as well, so no
  tangential force or torque ever acts; ``gran/hooke/history`` still stores (and updates)
  its per-contact shear history, which is what a history DEM code pays, while
  ``gran/hooke`` skips it. ``limit_damping`` is off (the dashpot may pull at the end of a
  contact, as froth's does), so the restitution is that of the analytic oscillator, up to
  the step: whether the last, separating step still sees an overlap depends on where the
  contact began within a step, and when it does the dashpot takes another
  ``2 zeta omega_n dt`` off the exit speed (5.5 % at ``dt`` = 1/50 of the contact time).

Setup
-----
``units si``, ``atom_style sphere`` (per-atom ``radius`` and ``rmass``, written through the
library's views of the atom arrays after ``create_atoms``), boundary ``f f f``, ``fix
nve/sphere`` (velocity Verlet; the dashpot sees the half-step velocity), ``comm_modify vel
yes``. The walls are the six planes of ``[box_lo, box_hi]``: three ``fix wall/gran`` with
``xplane``/``yplane``/``zplane lo hi`` and the same hooke law as the pairs (the wall style
is the pair style without ``gran/``). The LAMMPS box itself is padded by the largest radius
beyond the walls so a sphere pushed into a wall is never lost through the non-periodic
boundary.

The constant external force (``force``; in place of buoyancy) is ``fix addforce`` with
constants when it is one vector for all atoms (also when all ``N`` rows are equal), or with
atom-style variables reading a ``fix property/atom`` (``d_fx d_fy d_fz``) otherwise, which
LAMMPS evaluates every step (slower).

Neighbour list: ``neighbor <skin> bin`` with skin ``0.1 * max diameter`` (the pair cutoff is
the largest contact distance, so the list reaches ``1.1`` diameters), and ``neigh_modify
delay 0 every 1 check yes`` (rebuilt as soon as any sphere has moved half a skin). At
froth's bubble speeds (cm/s) and ``dt = 1e-5 s`` a 0.2 mm skin lasts hundreds of steps.

Threads: ``threads > 1`` passes ``-sf omp -pk omp <threads>`` (OPENMP package: the pair
style and ``nve/sphere`` get their ``/omp`` variants; ``fix wall/gran`` has none and stays
serial); ``threads = 1`` is plain serial LAMMPS, no suffix. One MPI rank always.

On a machine whose cores are busy with other work, libgomp's default spin-waiting makes
``threads = 2`` far slower than serial (measured here, 20,000 spheres, two cores at a load
average of 2.7-3.4 from other work: 0.5-3 M particle-steps/s at 2 threads against 6.6-7.9 M
serial; with ``OMP_WAIT_POLICY=passive`` 2 threads gave 5.3-7.6 M, about serial speed). The
module leaves ``OMP_WAIT_POLICY`` alone (it must be set before LAMMPS is first loaded) and
reports it, with the 1-minute load average before the run, in the result.

Timing: after a ``run 0`` (setup: neighbour lists, first forces) and ``warmup`` untimed
steps, only ``run <steps> pre no post no`` is timed (``time.perf_counter``). The contact count
(``compute contact/atom``, summed, halved) is taken afterwards by an untimed ``run 0``.

Loading: the wheel's ``liblammps.so`` links ``libmpi.so.12`` from the ``mpich`` wheel, which
lands in ``<venv>/lib``, off the loader's path; the module preloads it with ``ctypes``
(``RTLD_GLOBAL``) before ``import lammps``, so no ``LD_LIBRARY_PATH`` is needed. Install with
``bash scripts/install-peer.sh`` or ``pip install "lammps[mpi]"`` (plain ``lammps`` has no
MPI library at all and does not load).

``python -m froth.bench_lammps [N]`` runs the benchmark block (``hcp_block``) at threads 1
and 2 with both pair styles and prints JSON lines.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os
import sys
import time

import numpy as np

INSTALL_HINT = 'run `bash scripts/install-peer.sh` or `pip install "lammps[mpi]"` into the venv'
PAIR_STYLES = ("gran/hooke/history", "gran/hooke")
_MPI_SONAME = "libmpi.so.12"

_lammps_module = None
_unavailable: str | None = None
_probed = False


def _mpi_candidates() -> list[str]:
    """Where the mpich wheel's libmpi.so.12 may be, most likely first."""
    out: list[str] = []
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix, sys.exec_prefix)):
        out.append(os.path.join(prefix, "lib", _MPI_SONAME))
    try:  # the mpich distribution's own file list (data files installed into <prefix>/lib)
        from importlib.metadata import PackageNotFoundError, files

        try:
            for f in files("mpich") or ():
                if os.path.basename(str(f)) == _MPI_SONAME:
                    out.append(os.path.normpath(str(f.locate())))
        except PackageNotFoundError:
            pass
    except Exception:  # pragma: no cover - importlib.metadata always exists on 3.11
        pass
    try:  # next to the lammps package: <prefix>/lib/pythonX.Y/site-packages/lammps
        import importlib.util

        spec = importlib.util.find_spec("lammps")
        if spec is not None and spec.origin:
            pkg = os.path.dirname(spec.origin)
            out.append(os.path.normpath(os.path.join(pkg, "..", "..", "..", _MPI_SONAME)))
            out.extend(sorted(glob.glob(os.path.join(pkg, "..", "lammps.libs", "libmpi*.so*"))))
    except Exception:
        pass
    return list(dict.fromkeys(out))


def _preload_mpi() -> None:
    """Loads libmpi.so.12 globally if it is anywhere we know of (no-op if already loadable)."""
    for path in _mpi_candidates():
        if os.path.isfile(path):
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
                return
            except OSError:
                continue
    try:  # a system MPI on the loader's path
        ctypes.CDLL(_MPI_SONAME, mode=ctypes.RTLD_GLOBAL)
    except OSError:
        pass


def _load():
    """Imports lammps once and checks that the library loads with GRANULAR; caches why not."""
    global _lammps_module, _unavailable, _probed
    if _probed:
        return _lammps_module
    _probed = True
    try:
        import importlib.util

        if importlib.util.find_spec("lammps") is None:
            _unavailable = f"LAMMPS Python module not installed; {INSTALL_HINT}"
            return None
        _preload_mpi()
        import lammps  # noqa: PLC0415

        lmp = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        try:
            if not lmp.has_package("GRANULAR"):
                _unavailable = "LAMMPS lacks the GRANULAR package; " + INSTALL_HINT
                return None
        finally:
            lmp.close()
    except Exception as e:  # OSError from a missing libmpi/liblammps, ImportError, ...
        msg = " ".join(str(e).split()) or type(e).__name__
        _unavailable = f"LAMMPS cannot be loaded ({msg}); {INSTALL_HINT}"
        return None
    _lammps_module = lammps
    return lammps


def available() -> str | None:
    """None if LAMMPS (with GRANULAR) can be imported and started, else a one-line reason."""
    _load()
    return _unavailable


# --- argument checks -----------------------------------------------------------------------


def _fmt(v) -> str:
    try:
        a = np.asarray(v)
        s = np.array2string(a, threshold=6, precision=6) if a.ndim else repr(a.item())
    except Exception:
        s = repr(v)
    s = " ".join(s.split())
    return s if len(s) <= 80 else s[:77] + "..."


def _array(name, value, shape) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric array of shape {shape}, got {_fmt(value)}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} must be finite, got {float(a[idx])!r} at index {idx}")
    return a


def _positive(name, a: np.ndarray) -> None:
    if (a <= 0).any():
        i = int(np.argmax(a <= 0))
        raise ValueError(f"{name} must be positive, got {float(a.flat[i])!r} at index {i}")


def _scalar(name, value, *, allow_zero=False) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be finite and {need}, got {value!r}")
    return v


def _integer(name, value, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    return int(value)


def _check(x, radius, mass, stiffness, damping, dt, steps, force, box_lo, box_hi, threads, pair, warmup, v):
    try:
        n = len(x)
    except TypeError:
        raise ValueError(f"x must be an (N, 3) array of positions, got {_fmt(x)}") from None
    if n < 1:
        raise ValueError("x must hold at least one sphere, got 0")
    x = _array("x", x, (n, 3))
    radius = _array("radius", radius, (n,))
    _positive("radius", radius)
    mass = _array("mass", mass, (n,))
    _positive("mass", mass)
    k = _scalar("stiffness", stiffness)
    c = _scalar("damping", damping, allow_zero=True)
    dt = _scalar("dt", dt)
    steps = _integer("steps", steps, 1)
    warmup = _integer("warmup", warmup, 0)
    threads = _integer("threads", threads, 1)
    if pair not in PAIR_STYLES:
        raise ValueError(f"pair must be one of {PAIR_STYLES}, got {pair!r}")
    f = np.asarray(force, dtype=object)
    f = _array("force", force, (3,) if f.shape == (3,) else (n, 3))
    lo = _array("box_lo", box_lo, (3,))
    hi = _array("box_hi", box_hi, (3,))
    if (hi <= lo).any():
        raise ValueError(f"box_hi must exceed box_lo on every axis, got box_lo={_fmt(lo)} box_hi={_fmt(hi)}")
    outside = ((x <= lo) | (x >= hi)).any(axis=1)
    if outside.any():
        i = int(np.argmax(outside))
        raise ValueError(f"x: sphere {i} at {_fmt(x[i])} is not inside the box [{_fmt(lo)}, {_fmt(hi)}]")
    if v is not None:
        v = _array("v", v, (n, 3))
    return x, radius, mass, k, c, dt, steps, f, lo, hi, threads, warmup, v


def _num(v) -> str:
    """A float as LAMMPS reads it (full precision; never numpy's ``np.float64(...)``)."""
    return repr(float(v))


# --- the run -------------------------------------------------------------------------------


def run_lammps(
    x,
    radius,
    mass,
    *,
    stiffness,
    damping,
    dt,
    steps,
    force,
    box_lo,
    box_hi,
    threads=2,
    pair="gran/hooke/history",
    warmup=0,
    v=None,
) -> dict:
    """Runs LAMMPS on the spheres and times ``steps`` steps. SI units throughout.

    x (N, 3) [m], radius (N,) [m], mass (N,) [kg]; stiffness k [N/m] and damping C [kg/s]
    of the normal law ``F_n = k * overlap - C * v_n``, passed to LAMMPS as ``Kn = k`` and
    ``gamma_n = C / m_eff`` with ``m_eff = mean(mass) / 2`` (LAMMPS's gamma_n is per unit
    effective mass; walls, whose effective mass is the atom's, get ``C / mean(mass)``; see
    the module docstring); no tangential force (``Kt = gamma_t = xmu = 0``, dampflag 0).
    force: (3,) or (N, 3) constant force per atom [N]. Walls on all six faces of
    [box_lo, box_hi]. dt [s]; warmup untimed steps, then ``steps`` timed ones. threads:
    OpenMP threads (1 = serial, no suffix). pair: "gran/hooke/history" or "gran/hooke".
    v: optional (N, 3) initial velocities [m/s] (default at rest).

    Returns program, version, pair_style, particles, steps, dt, threads, warmup, wall_s,
    particle_steps_per_s, neighbor_skin, gamma_n, gamma_n_wall, omp_wait_policy,
    load_avg_1min, contacts (touching pairs at the end; omitted if the count fails), final_x
    and final_v ((N, 3), in input order).

    Raises ValueError naming the argument for bad input (checked before LAMMPS is loaded),
    RuntimeError if LAMMPS is missing or a sphere is lost.
    """
    x, radius, mass, k, c, dt, steps, f, lo, hi, threads, warmup, v = _check(
        x, radius, mass, stiffness, damping, dt, steps, force, box_lo, box_hi, threads, pair, warmup, v
    )
    lammps = _load()
    if lammps is None:
        raise RuntimeError(_unavailable)
    n = len(x)
    m_mean = float(mass.mean())
    gamma_n = c / (0.5 * m_mean)
    gamma_wall = c / m_mean
    skin = 0.1 * 2.0 * float(radius.max())
    pad = float(radius.max())
    wall_style = pair.removeprefix("gran/")
    uniform = f.ndim == 1 or bool((f == f[0]).all())

    args = ["-screen", "none", "-log", "none", "-nocite"]
    if threads > 1:
        args += ["-sf", "omp", "-pk", "omp", str(threads)]
    try:
        load_avg = os.getloadavg()[0]
    except OSError:
        load_avg = None
    lmp = lammps.lammps(cmdargs=args)
    try:
        blo, bhi = lo - pad, hi + pad
        lmp.commands_string(
            "\n".join(
                [
                    "units si",
                    "dimension 3",
                    "atom_style sphere",
                    "boundary f f f",
                    "comm_modify vel yes",
                    f"region box block {_num(blo[0])} {_num(bhi[0])} {_num(blo[1])} {_num(bhi[1])} {_num(blo[2])} {_num(bhi[2])}",
                    "create_box 1 box",
                ]
                + ([] if uniform else ["fix fprop all property/atom d_fx d_fy d_fz"])
            )
        )
        ids = np.arange(1, n + 1, dtype=np.int64)
        made = lmp.create_atoms(
            n,
            ids.tolist(),
            [1] * n,
            x.ravel().tolist(),
            None if v is None else v.ravel().tolist(),
        )
        if made != n or lmp.get_natoms() != n:
            raise RuntimeError(f"LAMMPS created {made} of {n} spheres")
        order = lmp.numpy.extract_atom("id").astype(np.int64) - 1
        lmp.numpy.extract_atom("radius")[:] = radius[order]
        lmp.numpy.extract_atom("rmass")[:] = mass[order]
        if not uniform:
            for col, name in enumerate(("d_fx", "d_fy", "d_fz")):
                lmp.numpy.extract_atom(name)[:] = f[order, col]
        force_cmd = (
            f"fix fadd all addforce {' '.join(map(_num, f if f.ndim == 1 else f[0]))}"
            if uniform
            else "variable fx atom d_fx\nvariable fy atom d_fy\nvariable fz atom d_fz\n"
            "fix fadd all addforce v_fx v_fy v_fz"
        )
        coeffs = f"{_num(k)} 0.0 {_num(gamma_n)} 0.0 0.0 0"
        wcoeffs = f"{_num(k)} 0.0 {_num(gamma_wall)} 0.0 0.0 0"
        lmp.commands_string(
            "\n".join(
                [
                    f"pair_style {pair} {coeffs}",
                    "pair_coeff * *",
                    f"neighbor {_num(skin)} bin",
                    "neigh_modify delay 0 every 1 check yes",
                    f"timestep {_num(dt)}",
                    "fix integrate all nve/sphere",
                    force_cmd,
                    f"fix wallx all wall/gran {wall_style} {wcoeffs} xplane {_num(lo[0])} {_num(hi[0])}",
                    f"fix wally all wall/gran {wall_style} {wcoeffs} yplane {_num(lo[1])} {_num(hi[1])}",
                    f"fix wallz all wall/gran {wall_style} {wcoeffs} zplane {_num(lo[2])} {_num(hi[2])}",
                    "thermo_style custom step",
                    "thermo 0",
                    "run 0 post no",
                ]
            )
        )
        if warmup:
            lmp.command(f"run {warmup} pre no post no")
        t0 = time.perf_counter()
        lmp.command(f"run {steps} pre no post no")
        wall_s = time.perf_counter() - t0
        if lmp.get_natoms() != n:
            raise RuntimeError(f"LAMMPS lost spheres: {lmp.get_natoms()} of {n} left")

        contacts = None
        try:
            lmp.commands_string(
                "compute ccount all contact/atom\ncompute csum all reduce sum c_ccount\n"
                "thermo_style custom step c_csum\nrun 0 post no"
            )
            contacts = int(round(float(lmp.extract_compute("csum", 0, 0)) / 2))
        except Exception:
            contacts = None

        order = lmp.numpy.extract_atom("id").astype(np.int64) - 1
        final_x = np.empty((n, 3))
        final_v = np.empty((n, 3))
        final_x[order] = lmp.numpy.extract_atom("x")[: len(order)]
        final_v[order] = lmp.numpy.extract_atom("v")[: len(order)]
        version = lmp.version()
    finally:
        lmp.close()

    out = {
        "program": "LAMMPS",
        "version": version,
        "pair_style": pair + ("/omp" if threads > 1 else ""),
        "particles": n,
        "steps": steps,
        "dt": dt,
        "threads": threads,
        "warmup": warmup,
        "wall_s": wall_s,
        "particle_steps_per_s": n * steps / wall_s,
        "neighbor_skin": skin,
        "gamma_n": gamma_n,
        "gamma_n_wall": gamma_wall,
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
        "load_avg_1min": load_avg,
    }
    if contacts is not None:
        out["contacts"] = contacts
    out["final_x"] = final_x
    out["final_v"] = final_v
    return out


# --- benchmark block -----------------------------------------------------------------------


def hcp_block(n: int, radius: float, *, spacing: float = 1.0):
    """``n`` equal spheres in hexagonal close packing (ABAB layers along z), centres
    ``2 * radius * spacing`` apart, in a square-footprint block; returns (x, box_lo, box_hi)
    with the walls one radius beyond the outermost centres (so the top layer just touches
    the lid and the side rows touch the side walls)."""
    n = _integer("n", n, 1)
    r = _scalar("radius", radius)
    d = 2.0 * r * _scalar("spacing", spacing)
    dy, dz = d * math.sqrt(3.0) / 2.0, d * math.sqrt(2.0 / 3.0)
    # A roughly cubic block: nx columns by ny rows per layer, nz layers.
    side = (n * d * dy * dz) ** (1.0 / 3.0)
    nx, ny = max(1, round(side / d)), max(1, round(side / dy))
    per_layer = nx * ny
    nz = -(-n // per_layer)
    pts = []
    for kz in range(nz):
        ox, oy = (0.5 * d, dy / 3.0) if kz % 2 else (0.0, 0.0)
        for jy in range(ny):
            sx = 0.5 * d if jy % 2 else 0.0
            for ix in range(nx):
                pts.append((ix * d + sx + ox, jy * dy + oy, kz * dz))
    x = np.array(pts[:n])
    x += r  # lowest centres one radius above the origin
    lo = np.zeros(3)
    hi = x.max(axis=0) + r
    return x, lo, hi


def _bench(n: int = 20_000, steps: int = 200, warmup: int = 50) -> list[dict]:
    r, rho_b, rho_w, g, k, e = 1e-3, 500.0, 1000.0, 9.81, 0.8, 0.25
    vol = 4.0 / 3.0 * math.pi * r**3
    m = rho_b * vol
    zeta = -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    c = 2.0 * zeta * math.sqrt(k * 0.5 * m)
    x, lo, hi = hcp_block(n, r)
    rows = []
    for pair in PAIR_STYLES:
        for th in (1, 2):
            res = run_lammps(
                x, np.full(n, r), np.full(n, m), stiffness=k, damping=c, dt=1e-5, steps=steps,
                force=np.array([0.0, 0.0, rho_w * g * vol]), box_lo=lo, box_hi=hi,
                threads=th, pair=pair, warmup=warmup,
            )
            res = {k_: v_ for k_, v_ in res.items() if not k_.startswith("final_")}
            rows.append(res)
    return rows


if __name__ == "__main__":
    import json

    why = available()
    if why:
        print(why, file=sys.stderr)
        sys.exit(3)
    for row in _bench(int(sys.argv[1]) if len(sys.argv) > 1 else 20_000):
        print(json.dumps(row), flush=True)
