"""Benchmark the peer simulator SPlisHSPlasH (PyPI ``pysplishsplash``) on a dam break.

Setup
-----
The scene mirrors SPlisHSPlasH's own ``DamBreakModel`` scene: one block of water in a
corner of a closed box tank, gravity ``-9.81`` along ``y``, simulated with

* DFSPH (``simulationMethod`` 4) with ``maxError`` / ``maxErrorV`` in percent,
* Akinci et al. 2012 particle boundaries (``boundaryHandlingMethod`` 0): the tank is a
  static, inverted unit box mesh (written to a temporary OBJ) that SPlisHSPlasH samples
  with boundary particles,
* the plain cubic spline kernel and gradient (``kernel``/``gradKernel`` 0; 2.19's own
  default is the *precomputed* cubic spline, so this module sets it explicitly),
* CFL time stepping (``cflMethod`` 1, ``cflFactor``, ``cflMaxTimeStepSize``),
* standard viscosity (``viscosityMethod`` 1), no surface tension, no vorticity,
* no output at all: partio/VTK/rigid-body/state export off, no GUI, no boundary cache.

``fluid_box`` and ``tank`` are ``((xmin, ymin, zmin), (xmax, ymax, zmax))`` in metres in
one world frame (y up); the defaults put a 1 m cube into the (min x, min y, min z) corner
of a 4 x 3 x 1.5 m tank. SPlisHSPlasH fills a fluid block on a regular grid of spacing
2r starting one spacing (2r) inside the block's minimum corner, with
``round(L / 2r) - 1`` particles per axis (so the block may touch the walls: particles
stay one spacing away from them). At r = 0.025 the default block has 19^3 = 6859
particles.

Notes for SPlisHSPlasH 2.19.0 found while writing this:

* ``import pysplishsplash`` segfaults in ``__glDispatchInit`` unless the system
  ``libGLdispatch.so.0`` (Debian ``libglvnd0``) is preloaded; the simulator therefore
  runs in a child process (``python -m froth.bench_peer --json ...``) with
  ``LD_PRELOAD`` and ``OMP_NUM_THREADS`` set, so a crash cannot take the caller down.
  ``bash scripts/install-peer.sh [VENV]`` installs the system libraries and the package.
* DFSPH solver settings are only read from a nested ``"DFSPH": {...}`` object inside
  ``Configuration`` (flat ``maxError`` keys are ignored), and a flat ``kernel`` key is
  ignored too; the child sets the kernels, solver tolerances and stop time through the
  parameter API after ``initSimulation()`` and checks every setting before it steps.
* Boundary models only exist after ``runSimulation()``'s deferred init, and stepping by
  hand (``timeStepNoGUI()``) before ``runSimulation()`` segfaults. The loop is therefore
  timed from inside ``setTimeStepCB`` (called once after every time step).

Timing: ``wall_s`` is ``time.perf_counter()`` from the first time-step callback to the
last one, so it covers ``steps - 1`` steps (``timed_steps``); ``particle_steps_per_s``
is ``fluid_particles * timed_steps / wall_s``. ``setup_s`` (``runSimulation()`` start to
the first callback: boundary sampling plus the first step) is reported separately.
SPlisHSPlasH stops once the simulated time exceeds ``stopAt``, so ``sim_time`` (the
simulated time reached) is slightly above the requested one.

The module imports with the standard library only; ``pysplishsplash`` is imported
lazily inside the child process.
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PEER_PACKAGE = "pysplishsplash"
INSTALL_HINT = "run `bash scripts/install-peer.sh` (optionally with the venv path) to install it"
_EXIT_NOT_INSTALLED = 3
_EXIT_CONFIG_MISMATCH = 4

_GLDISPATCH_DIRS = (
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/lib/x86_64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
)

# Unit cube centred at the origin; triangles wound outward (SPlisHSPlasH inverts it for
# the tank via "mapInvert"; Akinci sampling only needs the surface).
_UNIT_BOX_OBJ = """\
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 8 7
f 4 7 3
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
"""


def find_gldispatch() -> str | None:
    """Path of the system libGLdispatch.so.0 (from libglvnd0), or None."""
    for d in _GLDISPATCH_DIRS:
        for p in sorted(glob.glob(os.path.join(d, "libGLdispatch.so.0*"))):
            if os.path.isfile(p):
                return p
    return None


def _box(b) -> tuple[list[float], list[float]]:
    lo, hi = b
    lo = [float(v) for v in lo]
    hi = [float(v) for v in hi]
    if len(lo) != 3 or len(hi) != 3 or any(h <= l for l, h in zip(lo, hi)):
        raise ValueError(f"box must be ((x0,y0,z0),(x1,y1,z1)) with x1>x0 etc., got {b!r}")
    return lo, hi


def build_scene(
    particle_radius: float,
    sim_time: float,
    fluid_box=((0, 0, 0), (1, 1, 1)),
    tank=((0, 0, 0), (4, 3, 1.5)),
    max_error_percent: float = 0.05,
    max_error_v_percent: float = 0.1,
    cfl_factor: float = 1.0,
    cfl_max_dt: float = 0.005,
    viscosity: float = 0.01,
    geometry_file: str = "UnitBox.obj",
) -> dict:
    """The SPlisHSPlasH scene (JSON-ready dict) for the dam break described above."""
    flo, fhi = _box(fluid_box)
    tlo, thi = _box(tank)
    if any(f < t for f, t in zip(flo, tlo)) or any(f > t for f, t in zip(fhi, thi)):
        raise ValueError(f"fluid_box {fluid_box!r} is not inside tank {tank!r}")
    dfsph = {
        "maxIterations": 100,
        "maxError": float(max_error_percent),
        "maxIterationsV": 100,
        "maxErrorV": float(max_error_v_percent),
        "enableDivergenceSolver": True,
    }
    config = {
        "pause": False,
        "stopAt": float(sim_time),
        "particleRadius": float(particle_radius),
        "density0": 1000,
        "simulationMethod": 4,  # DFSPH
        "boundaryHandlingMethod": 0,  # Akinci et al. 2012
        "kernel": 0,  # cubic spline (ignored by 2.19's loader; set again via the API)
        "gradKernel": 0,
        "gravitation": [0.0, -9.81, 0.0],
        "timeStepSize": float(cfl_max_dt),
        "cflMethod": 1,
        "cflFactor": float(cfl_factor),
        "cflMaxTimeStepSize": float(cfl_max_dt),
        "numberOfStepsPerRenderUpdate": 1,
        "enablePartioExport": False,
        "enableVTKExport": False,
        "enableRigidBodyExport": False,
        "enableRigidBodyOBJExport": False,
        "enableRigidBodyPLYExport": False,
        "enableRigidBodyVTKExport": False,
        "enableStateExport": False,
        "enableAsyncExport": False,
        "DFSPH": dfsph,
    }
    config.update(dfsph)  # older loaders read these flat
    return {
        "Configuration": config,
        "Materials": [
            {
                "id": "Fluid",
                "density0": 1000,
                "viscosity": float(viscosity),
                "viscosityMethod": 1,  # standard
                "surfaceTension": 0.0,
                "surfaceTensionMethod": 0,
                "vorticityMethod": 0,
                "dragMethod": 0,
                "elasticityMethod": 0,
            }
        ],
        "RigidBodies": [
            {
                "geometryFile": geometry_file,
                "translation": [(l + h) / 2 for l, h in zip(tlo, thi)],
                "rotationAxis": [1, 0, 0],
                "rotationAngle": 0,
                "scale": [h - l for l, h in zip(tlo, thi)],
                "isDynamic": False,
                "isWall": True,
                "mapInvert": True,
                "mapThickness": 0.0,
                "mapResolution": [40, 30, 15],
            }
        ],
        "FluidBlocks": [
            {
                "id": "Fluid",
                "denseMode": 0,
                "start": flo,
                "end": fhi,
                "translation": [0, 0, 0],
                "scale": [1, 1, 1],
            }
        ],
    }


def run_splishsplash(
    particle_radius: float,
    sim_time: float,
    threads: int,
    fluid_box=((0, 0, 0), (1, 1, 1)),
    tank=((0, 0, 0), (4, 3, 1.5)),
    max_error_percent: float = 0.05,
    max_error_v_percent: float = 0.1,
    cfl_factor: float = 1.0,
    cfl_max_dt: float = 0.005,
    viscosity: float = 0.01,
    timeout_s: float = 1800,
    *,
    python: str | None = None,
    extra_env: dict | None = None,
) -> dict:
    """Run the SPlisHSPlasH DFSPH dam break headless in a child process; return timings.

    Returns a dict with fluid_particles, boundary_particles, steps, timed_steps,
    sim_time, wall_s, setup_s, particle_steps_per_s, peak_rss_mb, threads, version and
    config (the settings read back from the simulator). ``python`` is the interpreter
    that has pysplishsplash (default: this one); ``extra_env`` is merged into the
    child's environment (e.g. ``{"OMP_WAIT_POLICY": "passive"}``).

    Raises RuntimeError if pysplishsplash or the system libGLdispatch is missing (the
    message says to run ``bash scripts/install-peer.sh``), if the child crashes, fails,
    or runs past ``timeout_s``.
    """
    threads = int(threads)
    if threads < 1:
        raise ValueError("threads must be >= 1")
    # Validate in the caller so bad arguments fail fast and clearly.
    build_scene(particle_radius, sim_time, fluid_box, tank)
    gld = find_gldispatch()
    if gld is None:
        raise RuntimeError(
            "system libGLdispatch.so.0 (Debian package libglvnd0) not found, needed to "
            f"import {PEER_PACKAGE}; {INSTALL_HINT}"
        )

    env = dict(os.environ)
    if extra_env:
        env.update({str(k): str(v) for k, v in extra_env.items()})
    env["OMP_NUM_THREADS"] = str(threads)
    pre = env.get("LD_PRELOAD", "")
    env["LD_PRELOAD"] = gld + ((":" + pre) if pre and gld not in pre.split(":") else "")
    pkg_parent = str(Path(__file__).resolve().parent.parent)  # dir that holds froth/
    env["PYTHONPATH"] = pkg_parent + (
        (os.pathsep + env["PYTHONPATH"]) if env.get("PYTHONPATH") else ""
    )

    cmd = [
        python or sys.executable, "-m", "froth.bench_peer", "--json",
        "--particle-radius", repr(float(particle_radius)),
        "--sim-time", repr(float(sim_time)),
        "--threads", str(threads),
        "--fluid-box", json.dumps(_box(fluid_box)),
        "--tank", json.dumps(_box(tank)),
        "--max-error-percent", repr(float(max_error_percent)),
        "--max-error-v-percent", repr(float(max_error_v_percent)),
        "--cfl-factor", repr(float(cfl_factor)),
        "--cfl-max-dt", repr(float(cfl_max_dt)),
        "--viscosity", repr(float(viscosity)),
    ]
    # The parent owns the scratch folder (scene, mesh, SPlisHSPlasH's log), so it is
    # removed even when the child crashes or is killed.
    with tempfile.TemporaryDirectory(prefix="froth-peer-") as workdir:
        try:
            proc = subprocess.run(
                cmd + ["--workdir", workdir], env=env, stdin=subprocess.DEVNULL,
                capture_output=True, text=True, timeout=timeout_s,
            )
        except subprocess.TimeoutExpired as e:
            raise RuntimeError(
                f"SPlisHSPlasH run exceeded timeout_s={timeout_s} s and was killed"
            ) from e

    def tail(s: str, n: int = 2000) -> str:
        return s[-n:] if s else ""

    if proc.returncode == _EXIT_NOT_INSTALLED:
        raise RuntimeError(
            f"{PEER_PACKAGE} is not importable by {cmd[0]}; {INSTALL_HINT}\n"
            + tail(proc.stderr)
        )
    result = None
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            try:
                result = json.loads(line)
            except ValueError:
                pass
    if proc.returncode != 0 or result is None:
        if proc.returncode < 0:
            try:
                why = f"killed by {signal.Signals(-proc.returncode).name}"
            except ValueError:
                why = f"killed by signal {-proc.returncode}"
            if -proc.returncode == signal.SIGSEGV:
                why += f" (a segfault at import means LD_PRELOAD={gld} did not help)"
        else:
            why = f"exit status {proc.returncode}"
        raise RuntimeError(
            f"SPlisHSPlasH child process failed ({why}).\nstderr tail:\n{tail(proc.stderr)}"
            f"\nstdout tail:\n{tail(proc.stdout, 500)}"
        )
    return result


# ----------------------------------------------------------------------------------
# child side
# ----------------------------------------------------------------------------------

def _param_index(obj, name: str):
    for i in range(obj.numParameters()):
        if obj.getName(i) == name:
            return i
    return None


def _os_threads():
    """Threads in this process now (Linux), to confirm OMP_NUM_THREADS took effect."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _child_run(args) -> dict:
    import importlib.metadata
    import importlib.util
    import resource

    if importlib.util.find_spec(PEER_PACKAGE) is None:
        print(f"{PEER_PACKAGE} is not installed in {sys.executable}; {INSTALL_HINT}",
              file=sys.stderr)
        sys.exit(_EXIT_NOT_INSTALLED)
    version = importlib.metadata.version(PEER_PACKAGE)

    fluid_box = json.loads(args.fluid_box)
    tank = json.loads(args.tank)

    with contextlib.ExitStack() as stack:
        tmp = args.workdir or stack.enter_context(
            tempfile.TemporaryDirectory(prefix="froth-peer-"))
        (Path(tmp) / "UnitBox.obj").write_text(_UNIT_BOX_OBJ)
        scene = build_scene(
            args.particle_radius, args.sim_time, fluid_box, tank,
            args.max_error_percent, args.max_error_v_percent,
            args.cfl_factor, args.cfl_max_dt, args.viscosity,
        )
        scene_file = Path(tmp) / "dambreak.json"
        scene_file.write_text(json.dumps(scene, indent=1))

        import pysplishsplash as sph  # needs LD_PRELOAD of the system libGLdispatch

        base = sph.Exec.SimulatorBase()
        base.init(
            sceneFile=str(scene_file), programName="froth-bench-peer", useCache=False,
            outputDir=str(Path(tmp) / "out"), initialPause=False, useGui=False,
            stopAt=float(args.sim_time),
        )
        base.initSimulation()

        sim = sph.Simulation.getCurrent()
        ts = sim.getTimeStep()
        # Enforce what 2.19's scene loader may ignore.
        base.setValueFloat(base.STOP_AT, float(args.sim_time))
        for name in ("enablePartioExport", "enableVTKExport", "enableRigidBodyExport",
                     "enableRigidBodyOBJExport", "enableRigidBodyPLYExport",
                     "enableRigidBodyVTKExport", "enableStateExport", "enableAsyncExport"):
            i = _param_index(base, name)
            if i is not None:
                base.setValueBool(i, False)
        sim.setValueInt(sim.KERNEL_METHOD, sim.ENUM_KERNEL_CUBIC)
        sim.setValueInt(sim.GRAD_KERNEL_METHOD, sim.ENUM_GRADKERNEL_CUBIC)
        sim.setValueFloat(sim.CFL_FACTOR, float(args.cfl_factor))
        sim.setValueFloat(sim.CFL_MAX_TIMESTEPSIZE, float(args.cfl_max_dt))
        ts.setValueFloat(ts.MAX_ERROR, float(args.max_error_percent))
        ts.setValueFloat(ts.MAX_ERROR_V, float(args.max_error_v_percent))

        nfm = sim.numberOfFluidModels()
        fm = sim.getFluidModel(0)
        visc = fm.getViscosityBase()
        config = {
            "simulationMethod": sim.getValueInt(sim.SIMULATION_METHOD),
            "boundaryHandlingMethod": sim.getValueInt(sim.BOUNDARY_HANDLING_METHOD),
            "kernel": sim.getValueInt(sim.KERNEL_METHOD),
            "gradKernel": sim.getValueInt(sim.GRAD_KERNEL_METHOD),
            "timeStep": type(ts).__name__,
            "particleRadius": sim.getParticleRadius(),
            "maxError": ts.getValueFloat(ts.MAX_ERROR),
            "maxErrorV": ts.getValueFloat(ts.MAX_ERROR_V),
            "enableDivergenceSolver": ts.getValueBool(ts.USE_DIVERGENCE_SOLVER),
            "cflMethod": sim.getValueInt(sim.CFL_METHOD),
            "cflFactor": sim.getValueFloat(sim.CFL_FACTOR),
            "cflMaxTimeStepSize": sim.getValueFloat(sim.CFL_MAX_TIMESTEPSIZE),
            "gravitation": [float(g) for g in sim.getVec3ValueReal(sim.GRAVITATION)],
            "viscosityMethod": type(visc).__name__ if visc is not None else None,
            "viscosity": (visc.getValueFloat(visc.VISCOSITY_COEFFICIENT)
                          if visc is not None and hasattr(visc, "VISCOSITY_COEFFICIENT")
                          else None),
            "surfaceTensionMethod": fm.getValueInt(fm.SURFACE_TENSION_METHOD),
            "vorticityMethod": fm.getValueInt(fm.VORTICITY_METHOD),
            "stopAt": base.getValueFloat(base.STOP_AT),
            "fluidModels": nfm,
        }

        def close(a, b):
            return b is not None and abs(a - b) <= 1e-6 * max(1.0, abs(a))

        wanted = [
            ("simulationMethod", config["simulationMethod"] == sim.ENUM_SIMULATION_DFSPH),
            ("boundaryHandlingMethod", config["boundaryHandlingMethod"] == sim.ENUM_AKINCI2012),
            ("kernel", config["kernel"] == sim.ENUM_KERNEL_CUBIC),
            ("gradKernel", config["gradKernel"] == sim.ENUM_GRADKERNEL_CUBIC),
            ("timeStep", config["timeStep"] == "TimeStepDFSPH"),
            ("particleRadius", close(args.particle_radius, config["particleRadius"])),
            ("maxError", close(args.max_error_percent, config["maxError"])),
            ("maxErrorV", close(args.max_error_v_percent, config["maxErrorV"])),
            ("cflMethod", config["cflMethod"] == sim.ENUM_CFL_STANDARD),
            ("cflFactor", close(args.cfl_factor, config["cflFactor"])),
            ("cflMaxTimeStepSize", close(args.cfl_max_dt, config["cflMaxTimeStepSize"])),
            ("viscosityMethod", config["viscosityMethod"] == "Viscosity_Standard"),
            ("viscosity", close(args.viscosity, config["viscosity"])),
            ("surfaceTensionMethod", config["surfaceTensionMethod"] == 0),
        ]
        bad = [k for k, ok in wanted if not ok]
        if bad:
            print("SPlisHSPlasH did not take these settings: "
                  + ", ".join(f"{k}={config[k]!r}" for k in bad), file=sys.stderr)
            sys.exit(_EXIT_CONFIG_MISMATCH)

        stamps: list[float] = []
        counts = {}

        iters = {"density": 0, "divergence": 0}

        def on_step():
            stamps.append(time.perf_counter())
            if len(stamps) > 1:
                # The solvers' iterations of this step (the first, untimed step not counted).
                iters["density"] += ts.getValueInt(ts.SOLVER_ITERATIONS)
                iters["divergence"] += ts.getValueInt(ts.SOLVER_ITERATIONS_V)
            if len(stamps) == 1:
                counts["fluid"] = sum(
                    sim.getFluidModel(i).numActiveParticles() for i in range(nfm))
                nb = 0
                for i in range(sim.numberOfBoundaryModels()):
                    bm = sim.getBoundaryModel(i)
                    if hasattr(bm, "numberOfParticles"):
                        nb += bm.numberOfParticles()
                counts["boundary"] = nb
                counts["os_threads"] = _os_threads()

        base.setTimeStepCB(on_step)
        t_start = time.perf_counter()
        base.runSimulation()
        sim_time_reached = float(sph.TimeManager.getCurrent().getTime())
        fluid_end = sum(sim.getFluidModel(i).numActiveParticles() for i in range(nfm))
        # Sanity: where the fluid ended up (particles leaking through the walls show here).
        lo = [float("inf")] * 3
        hi = [float("-inf")] * 3
        for i in range(nfm):
            m = sim.getFluidModel(i)
            for j in range(m.numActiveParticles()):
                x = m.getPosition(j)
                for k in range(3):
                    lo[k] = min(lo[k], float(x[k]))
                    hi[k] = max(hi[k], float(x[k]))
        peak_rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    steps = len(stamps)
    if steps < 2:
        raise RuntimeError(f"only {steps} time step(s) ran; increase sim_time")
    wall_s = stamps[-1] - stamps[0]
    timed_steps = steps - 1
    fluid = counts["fluid"]
    return {
        "fluid_particles": fluid,
        "fluid_particles_end": fluid_end,
        "fluid_bbox_end": [lo, hi],
        "boundary_particles": counts["boundary"],
        "steps": steps,
        "timed_steps": timed_steps,
        "sim_time": sim_time_reached,
        "wall_s": wall_s,
        "setup_s": stamps[0] - t_start,
        "particle_steps_per_s": fluid * timed_steps / wall_s if wall_s > 0 else float("nan"),
        "density_iterations_per_step": iters["density"] / timed_steps,
        "divergence_iterations_per_step": iters["divergence"] / timed_steps,
        "peak_rss_mb": peak_rss_mb,
        "threads": int(os.environ.get("OMP_NUM_THREADS", "0") or 0),
        "os_threads": counts.get("os_threads"),
        "version": version,
        "config": config,
    }


def _main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m froth.bench_peer",
        description="Run the SPlisHSPlasH DFSPH dam-break benchmark. Without --json the "
                    "run happens in a child process (with LD_PRELOAD/OMP_NUM_THREADS set); "
                    "with --json this process runs it itself (it must already have them).",
    )
    p.add_argument("--json", action="store_true",
                   help="run in this process and print one JSON line (child mode)")
    p.add_argument("--particle-radius", type=float, default=0.025)
    p.add_argument("--sim-time", type=float, default=0.05)
    p.add_argument("--threads", type=int, default=int(os.environ.get("OMP_NUM_THREADS", 2)))
    p.add_argument("--fluid-box", default=json.dumps([[0, 0, 0], [1, 1, 1]]),
                   help="JSON [[x0,y0,z0],[x1,y1,z1]]")
    p.add_argument("--tank", default=json.dumps([[0, 0, 0], [4, 3, 1.5]]),
                   help="JSON [[x0,y0,z0],[x1,y1,z1]]")
    p.add_argument("--max-error-percent", type=float, default=0.05)
    p.add_argument("--max-error-v-percent", type=float, default=0.1)
    p.add_argument("--cfl-factor", type=float, default=1.0)
    p.add_argument("--cfl-max-dt", type=float, default=0.005)
    p.add_argument("--viscosity", type=float, default=0.01)
    p.add_argument("--timeout-s", type=float, default=1800)
    p.add_argument("--workdir", default=None,
                   help="existing scratch folder for the scene files (child mode)")
    args = p.parse_args(argv)

    if not args.json:
        res = run_splishsplash(
            args.particle_radius, args.sim_time, args.threads,
            json.loads(args.fluid_box), json.loads(args.tank),
            args.max_error_percent, args.max_error_v_percent,
            args.cfl_factor, args.cfl_max_dt, args.viscosity, args.timeout_s,
        )
        print(json.dumps(res))
        return 0

    # Child mode. SPlisHSPlasH logs to C++ std::cout; send fd 1 to stderr while it runs
    # so that stdout carries only the result line.
    sys.stdout.flush()
    saved_stdout = os.dup(1)
    os.dup2(2, 1)
    try:
        res = _child_run(args)
    finally:
        sys.stdout.flush()
        os.dup2(saved_stdout, 1)
        os.close(saved_stdout)
    sys.stdout.write(json.dumps(res) + "\n")
    sys.stdout.flush()
    sys.stderr.flush()
    # Skip interpreter teardown: SPlisHSPlasH's static destructors are not worth risking
    # a crash after the result is out.
    os._exit(0)


if __name__ == "__main__":
    sys.exit(_main())
