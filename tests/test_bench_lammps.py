"""froth.bench_lammps: the LAMMPS DEM peer (linear normal spring-dashpot).

The physics tests need LAMMPS (`bash scripts/install-peer.sh` or `pip install "lammps[mpi]"`)
and are skipped without it; the argument checks run everywhere."""

import math
import sys

import numpy as np
import pytest

from froth import bench_lammps as bl

WHY = bl.available()
needs_lammps = pytest.mark.skipif(WHY is not None, reason=f"LAMMPS not available: {WHY}")

R = 1e-3  # sphere radius [m]
M = 500.0 * 4.0 / 3.0 * math.pi * R**3  # a 1 mm sphere of density 500 kg/m^3 [kg]
K = 0.8  # normal stiffness [N/m]
E = 0.25  # restitution
ZETA = -math.log(E) / math.sqrt(math.pi**2 + math.log(E) ** 2)
M_EFF = M / 2
C = 2 * ZETA * math.sqrt(K * M_EFF)  # normal dashpot [kg/s]
T_CONTACT = math.pi * math.sqrt(M_EFF / K) / math.sqrt(1 - ZETA**2)
BUOYANCY = 1000.0 * 9.81 * 4.0 / 3.0 * math.pi * R**3  # rho g V of a 1 mm bubble in water [N]


def _args(**over):
    a = dict(
        x=[[0.0, 0.0, 0.0], [0.003, 0.0, 0.0]],
        radius=[R, R],
        mass=[M, M],
        stiffness=K,
        damping=C,
        dt=1e-5,
        steps=10,
        force=[0.0, 0.0, 0.0],
        box_lo=[-0.01] * 3,
        box_hi=[0.01] * 3,
    )
    a.update(over)
    return a


def _run(**over):
    a = _args(**over)
    return bl.run_lammps(a.pop("x"), a.pop("radius"), a.pop("mass"), **a)


# --- argument checks (no LAMMPS needed: they come first) -------------------------------------


@pytest.mark.parametrize(
    "name, value",
    [
        ("x", [[0.0, 0.0], [1.0, 1.0]]),
        ("x", [[0.0, 0.0, float("nan")], [0.003, 0.0, 0.0]]),
        ("x", [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]]),  # outside the box
        ("radius", [R]),
        ("radius", [R, -R]),
        ("radius", [R, float("inf")]),
        ("mass", [M, 0.0]),
        ("mass", [[M, M]]),
        ("stiffness", 0.0),
        ("stiffness", float("nan")),
        ("damping", -1.0),
        ("dt", 0.0),
        ("dt", float("nan")),
        ("dt", "fast"),
        ("steps", 0),
        ("steps", 2.5),
        ("warmup", -1),
        ("threads", 0),
        ("force", [0.0, 1.0]),
        ("force", [[0.0, 0.0, 1.0]] * 3),
        ("force", [0.0, float("nan"), 0.0]),
        ("box_lo", [0.0, 0.0]),
        ("box_hi", [0.01, -0.02, 0.01]),
        ("pair", "lj/cut"),
    ],
)
def test_bad_arguments_raise_value_error_naming_the_argument(name, value):
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        _run(**{name: value})


def test_empty_x_is_rejected():
    with pytest.raises(ValueError, match=r"^x\b"):
        _run(x=np.zeros((0, 3)), radius=[], mass=[])


def test_missing_lammps_raises_runtime_error_with_install_hint(monkeypatch):
    monkeypatch.setattr(bl, "_probed", False)
    monkeypatch.setattr(bl, "_lammps_module", None)
    monkeypatch.setattr(bl, "_unavailable", None)
    monkeypatch.setitem(sys.modules, "lammps", None)  # importlib.util.find_spec -> None
    why = bl.available()
    assert isinstance(why, str) and "\n" not in why and "install-peer.sh" in why
    with pytest.raises(RuntimeError, match="install-peer.sh"):
        _run()


def test_hcp_block_has_no_overlaps_and_fits_the_box():
    x, lo, hi = bl.hcp_block(300, R)
    assert x.shape == (300, 3)
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    d[np.diag_indices(300)] = np.inf
    assert d.min() > 2 * R * (1 - 1e-9)
    assert (x - R >= lo - 1e-12).all() and (x + R <= hi + 1e-12).all()
    assert np.isclose((x[:, 2] + R).max(), hi[2])  # the top layer touches the lid


# --- physics (LAMMPS) --------------------------------------------------------------------------


def _head_on(dt, phase):
    """Two equal spheres approaching at 2u; contact starts `phase` of a step after step 3.
    Returns separation speed / approach speed after the collision."""
    u = 0.05
    gap = 2 * u * dt * (3 + phase)
    steps = int((1.5 * T_CONTACT + gap / (2 * u)) / dt) + 5
    x = [[-R - gap / 2, 0.0, 0.0], [R + gap / 2, 0.0, 0.0]]
    v = [[u, 0.0, 0.0], [-u, 0.0, 0.0]]
    res = _run(x=x, v=v, dt=dt, steps=steps, box_lo=[-0.05] * 3, box_hi=[0.05] * 3, threads=1)
    assert res["contacts"] == 0  # apart again
    fv = res["final_v"]
    return (fv[1, 0] - fv[0, 0]) / (2 * u)


@needs_lammps
def test_head_on_restitution_matches_e_so_gamma_n_is_c_over_m_eff():
    # dt = 1/50 of the contact time. Whether the last, separating step still sees a (tiny)
    # overlap depends on where the contact starts within a step (about half of the onset
    # phases here); when it does, the dashpot pulls for one more full step and takes
    # 2 zeta omega_n dt (5.5 % at this dt) off the exit speed, a first-order artefact of a
    # spring-dashpot stepped by velocity Verlet, not of the mapping. So the measured ratio is
    # e or e * (1 - 2 zeta omega_n dt), each within 1 %; a wrong gamma_n (e.g. C / m instead
    # of C / m_eff) would give neither (e = 0.5 for a factor 2).
    dt = T_CONTACT / 50
    kick = 2 * ZETA * math.sqrt(K / M_EFF) * dt
    ratios = np.array([_head_on(dt, p) for p in np.arange(8) / 8]) / E
    clean = abs(ratios - 1) < 0.01
    assert clean.any() and abs(ratios.max() - 1) < 0.01, ratios
    assert (clean | (abs(ratios - (1 - kick)) < 0.01)).all(), ratios


@needs_lammps
@pytest.mark.parametrize("pair", bl.PAIR_STYLES)
@pytest.mark.parametrize("threads", [1, 2])
def test_sphere_pushed_against_the_lid_rests_at_overlap_f_over_k(pair, threads):
    top = 0.01
    res = _run(
        x=[[0.0, 0.0, top - R]], radius=[R], mass=[M], force=[0.0, 0.0, BUOYANCY],
        dt=T_CONTACT / 50, steps=2000, threads=threads, pair=pair,
    )
    overlap = res["final_x"][0, 2] + R - top
    assert abs(overlap / (BUOYANCY / K) - 1) < 0.02
    assert res["particles"] == 1 and res["steps"] == 2000 and res["threads"] == threads
    assert res["pair_style"].startswith(pair) and res["particle_steps_per_s"] > 0


@needs_lammps
def test_per_atom_forces_push_each_sphere_into_its_own_wall():
    f = np.array([[0.0, 0.0, BUOYANCY], [0.0, 0.0, -2 * BUOYANCY]])
    res = _run(
        x=[[0.0, 0.0, 0.01 - R], [0.0, 0.0, -0.01 + R]], force=f, dt=T_CONTACT / 50, steps=2000
    )
    z = res["final_x"][:, 2]
    assert np.allclose([z[0] + R - 0.01, -0.01 - (z[1] - R)], [BUOYANCY / K, 2 * BUOYANCY / K], rtol=0.02)
