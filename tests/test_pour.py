"""A pour: the liquid that lands in the glass packs to its rest density while the stream goes on
falling into it (it does not hold an expanded state)."""

import numpy as np

import froth
from conftest import run_to


def test_poured_liquid_packs_to_rest_density():
    # The ale preview, liquid only: a 16 mm stream at 1.5 m/s into the mug (inner radius 40 mm,
    # base at 15 mm), 1.5 s of its 2.4 s pour, about 2,000 particles of 3 mm.
    scene = froth.load_scene(
        str(froth.scene_path("ale")),
        [("bubbles.enabled", "false"), ("simulation.end_time", "1.5")],
        True,
    )
    world = froth.World(scene, 0)
    rho0 = world.rest_density
    run_to(world, 1.5)
    x = world.positions()
    r = np.hypot(x[:, 0], x[:, 1])
    # The bulk: off the wall and the base by about two particle diameters, below the surface
    # (the liquid stands about 70 mm above the base at 1.5 s).
    bulk = (r < 0.028) & (x[:, 2] > 0.027) & (x[:, 2] < 0.06)
    assert bulk.sum() > 200
    rho = np.median(world.densities()[bulk])
    # A warm-start band in the divergence solve (tried 2026-12-17, `dfsph::WARM_BAND`) held the
    # landed liquid at 0.74 of rest density here (0.79-0.83 in the whole preview pour, whose full
    # mug then overflowed); without it the bulk is within 0.2 % of rest. Tolerance 1 %: the
    # density solve's own error is 0.05 %.
    assert abs(rho / rho0 - 1.0) < 0.01, f"bulk density {rho:.1f} against rest {rho0}"
