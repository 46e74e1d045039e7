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


def _pour_at(no_slip: bool | None, t: float = 0.3):
    """The ale's pour, liquid only, at 1.6 mm particles (twice the paper's 0.8 mm, an eighth as
    many), to `t`: the far side's liquid height (95th percentile of the particles in the half
    of the glass away from the stream, out of the stream's column) and the median speed of the
    liquid out of the stream. `no_slip` None: the scene's own glass."""
    sets = [("bubbles.enabled", "false"), ("simulation.end_time", repr(t)), ("liquid.particle_radius", "0.0016")]
    if no_slip is not None:
        sets.append(("solid[0].no_slip", "true" if no_slip else "false"))
    world = froth.World(froth.load_scene(str(froth.scene_path("ale")), sets, False), 0)
    run_to(world, t)
    x, v = world.positions(), world.velocities()
    stream = np.asarray(froth.Scene("ale").get("emitter[0].position")[:2], float)  # the pour, off the axis
    out_of_stream = np.hypot(x[:, 0] - stream[0], x[:, 1] - stream[1]) > 0.012
    far = out_of_stream & (x[:, 0] * stream[0] < 0.0)
    return float(np.percentile(x[far, 2], 95)), float(np.median(np.linalg.norm(v[out_of_stream], axis=1)))


def test_the_pours_glass_holds_the_beer_it_wets():
    # Regression: the pour scenes' mug was free-slip (a solid's default), and at the paper's
    # scale the stream, landing at 2.6 m/s along the wall, ran across the floor and up the far
    # wall as a sheet that nothing slowed: over the rim within 0.7 s, 1 % of the beer and 1,963
    # foam bubbles over it (docs/reproduction.md, "At the paper's scale: the ale, and the
    # glass's walls"). Beer wets glass and does not slip on it: the scenes' glass is no-slip,
    # with the beer's own viscosity. Measured by `_pour_at` at 0.3 s: free slip 83 mm far-side
    # height and 1.00 m/s, the scene's glass 42 mm and 0.38 m/s (the full-resolution runs at
    # 0.7 s: 143 against 66 mm, 0.64 against 0.22 m/s).
    free_height, free_speed = _pour_at(False)
    height, speed = _pour_at(None)
    assert height < 0.7 * free_height, (height, free_height)
    assert speed < 0.6 * free_speed, (speed, free_speed)
    for name in ("ale", "stout", "overpour"):
        scene = froth.Scene(name)
        assert scene.get("solid[0].no_slip") is True, name
        assert scene.get("liquid.wall_viscosity") == scene.get("liquid.viscosity.kinematic"), name
