"""`froth bench --bubbles N`: the bubbly box runs, reports both figures under their JSON keys,
and is built right (no two bubbles in one place, every bubble inside the tank)."""

import json

import numpy as np
import pytest

from froth import bench_bubbles as bb
from froth.cli import main as froth_main


def test_bubble_bench_reports_both_figures(tmp_path, capsys):
    out = tmp_path / "b.json"
    rc = froth_main(["bench", "--bubbles", "600", "--bubble-steps", "3", "--bubble-warmup", "1", "--threads", "2",
                     "--no-peer", "--json", str(out)])
    assert rc == 0
    res = json.loads(out.read_text())
    (row,) = res["results"]
    assert row["bubbles"] == 600
    f = row["froth"]
    assert f["steps"] == 3 and f["bubbles_end"] > 500
    # Both figures, measured: positive and finite, and consistent with their parts.
    assert 0 < row["bubble_steps_per_s"] == pytest.approx(f["bubble_steps"] / f["bubble_phase_s"])
    assert 0 < row["contact_substeps_per_s"] == pytest.approx(f["contact_substeps"] / f["motion_s"])
    # The raft is in contact and sub-stepped; the bubble steps count every bubble of every step.
    assert f["contact_substeps"] >= 300 * 3 * 2
    assert f["bubble_steps"] >= 3 * 500
    assert sum(f["stage_s"].values()) == pytest.approx(f["bubble_phase_s"])
    assert "bubble-steps/s" in capsys.readouterr().out


def test_bubble_bench_refuses_a_bad_count(capsys):
    with pytest.raises(SystemExit) as e:
        froth_main(["bench", "--bubbles", "5"])
    assert e.value.code == 2
    assert "--bubbles: '5': 5 is out of range; allowed 100 to 2000000 bubbles" in capsys.readouterr().err


@pytest.mark.parametrize("n", [600, 20000])
def test_the_box_puts_every_bubble_in_its_own_place_inside_the_tank(n):
    # Regression: the first raft generator folded lattice points beyond the wall back onto their
    # neighbours, so some bubbles sat on top of each other (LAMMPS then stopped: "Non-numeric atom
    # coords"; froth skips a pair at zero distance, so the two never parted).
    b = bb.box_for(n)
    raft = bb._raft(b["side"], n - b["swarm"], b["depth"])
    swarm, radii = bb._swarm(b["side"], b["cols"], b["swarm"], np.random.default_rng(1))
    assert len(raft) + len(swarm) == n
    for x, r in ((raft, np.full(len(raft), bb.R_RAFT)), (swarm, radii)):
        assert (x[:, :2] - r[:, None] >= -1e-12).all() and (x[:, :2] + r[:, None] <= b["side"] + 1e-12).all()
        assert (x[:, 2] - r >= 0).all()
    both = np.concatenate([raft, swarm])
    assert len(np.unique(np.round(both / 1e-6).astype(np.int64), axis=0)) == n
    # Raft neighbours overlap a hair (they bond), none by more than 0.2 % of a diameter.
    d = np.linalg.norm(raft[:, None, :] - raft[None, :, :], axis=2) if n <= 1000 else None
    if d is not None:
        np.fill_diagonal(d, 1.0)
        assert d.min() >= 2 * bb.R_RAFT * 0.998


def test_bubble_law_is_the_engine_s_contact_law():
    # What the DEM peer is given, against eqs. (1)-(3) with the box's parameters worked by hand:
    # inertia V (rho_gas + phi rho_liq + C_m rho_air) in the air, the stiffness floor
    # rho_liq g (4/3) pi r^2 / overlap_limit, C = 2 zeta sqrt(k m/2), t = pi sqrt(m/2/k) / sqrt(1 - zeta^2).
    import math

    world, _ = bb.build(600, 1)
    r = 1e-3
    law = world.bubble_law(r, 0.0)
    v = 4 / 3 * math.pi * r**3
    rho_l, rho_g, rho_a, phi, cm, e, g = 1010.0, 1.84, 1.2, 0.05, 0.5, 0.25, 9.81
    m = v * (rho_g + phi * rho_l + cm * rho_a)
    k = max(0.01, rho_l * g * 4 / 3 * math.pi * r**2 / 0.05)
    zeta = -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    assert law["inertia"] == pytest.approx(m, rel=1e-12)
    assert law["buoyancy"] == pytest.approx(v * (rho_a - rho_g - phi * rho_l) * g, rel=1e-12)
    assert law["stiffness"] == pytest.approx(k, rel=1e-12)
    assert law["damping"] == pytest.approx(2 * zeta * math.sqrt(k * m / 2), rel=1e-12)
    assert law["contact_time"] == pytest.approx(math.pi * math.sqrt(m / 2 / k) / math.sqrt(1 - zeta**2), rel=1e-12)
    # In the liquid the added mass is the liquid's and buoyancy lifts.
    wet = world.bubble_law(r, 1.0)
    assert wet["inertia"] == pytest.approx(v * (rho_g + cm * rho_l), rel=1e-12)
    assert wet["buoyancy"] == pytest.approx(v * (rho_l - rho_g) * g, rel=1e-12)
    with pytest.raises(ValueError, match="immersion 2"):
        world.bubble_law(r, 2.0)
