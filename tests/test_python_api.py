"""The Python API (docs/python.md): scenes loaded and changed by dotted name, simulations
stepped, read and written as numpy arrays, one exception tree.

Round trips: what the API reads is what the engine holds; a parameter set from Python gives
the same resolved scene as the same parameter in a file; a run written from Python is the run
`froth run` writes; a saved simulation resumes exactly."""

import math
from pathlib import Path

import numpy as np
import pytest

import froth
from conftest import TINY_RUN, froth_cmd

# A block of 6 x 6 x 6 particles falling freely: no solid, no bubbles. Its internal forces
# (pressure, viscosity) are pair forces, equal and opposite, so they leave its momentum alone.
FREE_BLOCK = """
name = "free"
[simulation]
end_time = 0.05
fps = 100
[liquid]
particle_radius = "5 mm"
[[fluid]]
min = [0.2, 0.2, 0.2]
max = [0.26, 0.26, 0.26]
[domain]
min = [0, 0, 0]
max = [0.5, 0.5, 0.5]
"""


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY_RUN)
    return p


def test_scene_loads_by_name_or_path_and_sets_by_dotted_name(tiny):
    s = froth.Scene.load("ale", preview=True)
    assert s.name == "ale" and s.preview and s.path.name == "ale.toml"
    assert s.get("liquid.particle_radius") == pytest.approx(0.003)  # the [preview] value
    assert s.set("bubbles.restitution", 0.3) is s
    s.set("emitter[0].speed", "1.2 m/s").set("render.look", "stout")
    assert s.get("bubbles.restitution") == 0.3
    assert s.get("emitter[0].speed") == pytest.approx(1.2)
    assert s.get("render.look") == "stout"
    assert s.sets == {"bubbles.restitution": "0.3", "emitter[0].speed": "1.2 m/s", "render.look": "stout"}
    s.set("bubbles.nucleation.solids", ["mug"]).set("emitter[0].position", np.array([-0.03, 0.0, 0.25]))
    assert s.get("bubbles.nucleation.solids") == ["mug"] and s.get("emitter[0].position") == [-0.03, 0.0, 0.25]
    # A path as str or os.PathLike.
    assert froth.Scene.load(tiny).to_toml() == froth.Scene.load(str(tiny)).to_toml()


def test_a_parameter_set_from_python_equals_the_same_in_a_file(tmp_path, tiny):
    """The resolved scene (every default filled in, SI units) is the same TOML, whether the
    value comes from a file, from `Scene.set` as a number, or as a string with a unit."""
    edited = tmp_path / "edited" / "tiny.toml"
    edited.parent.mkdir()
    edited.write_text(TINY_RUN.replace('particle_radius = "10 mm"', 'particle_radius = "12 mm"')
                      .replace("[bubbles]\n", "[bubbles]\nrestitution = 0.3\n"))
    from_file = froth.Scene.load(edited).to_toml()
    as_number = froth.Scene.load(tiny).set("liquid.particle_radius", 0.012).set("bubbles.restitution", 0.3)
    as_unit = froth.Scene.load(tiny, sets={"liquid.particle_radius": "12 mm", "bubbles.restitution": "0.3"})
    assert as_number.to_toml() == from_file
    assert as_unit.to_toml() == from_file
    # --set on the command line gives the same run scene.
    rc, _, err = froth_cmd("run", tiny, "--set", "liquid.particle_radius=12 mm", "--set", "bubbles.restitution=0.3",
                           "--until", "0.1", "--out", tmp_path / "cli", "--quiet")
    assert rc == 0, err
    assert (tmp_path / "cli" / "scene.toml").read_text() == from_file


def test_bad_names_types_and_ranges_raise_clear_exceptions(tiny):
    s = froth.Scene.load(tiny)
    before = s.to_toml()
    with pytest.raises(froth.ParameterError) as e:
        s.set("bubbles.restitutio", 0.3)
    assert e.value.name == "bubbles.restitutio" and e.value.value == 0.3
    assert e.value.problems[0].field == "bubbles.restitutio"
    assert "did you mean `restitution`" in str(e.value)
    with pytest.raises(froth.ParameterError, match=r"bubbles.restitution: -1 is out of range; allowed \(0, 1\]"):
        s.set("bubbles.restitution", -1)
    with pytest.raises(froth.ParameterError, match="is not a number"):
        s.set("bubbles.restitution", "3 mm")
    with pytest.raises(froth.ParameterError, match="is not a parameter value"):
        s.set("bubbles.restitution", object())
    with pytest.raises(froth.ParameterError, match="dotted name"):
        s.set("", 1)
    with pytest.raises(froth.ParameterError, match="no such parameter"):
        s.get("liquid.nothing")
    assert s.to_toml() == before  # a refused set leaves the scene as it was
    with pytest.raises(froth.UnknownSceneError, match="neither a scene file nor a shipped scene"):
        froth.Scene.load("no_such_scene")
    # All of them are froth's, and also the standard exceptions they extend.
    assert issubclass(froth.ParameterError, froth.SceneError)
    assert issubclass(froth.SceneError, froth.FrothError) and issubclass(froth.SceneError, ValueError)
    assert issubclass(froth.UnknownSceneError, FileNotFoundError)
    for cls in (froth.SimulationError, froth.CheckpointError, froth.ArgumentError, froth.RunDirError, froth.ResumeError):
        assert issubclass(cls, froth.FrothError)


def test_engine_errors_arrive_as_froth_exceptions(tmp_path, tiny):
    sim = froth.Simulation(tiny)
    with pytest.raises(froth.ArgumentError, match="max_dt"):
        sim.step(-1.0)
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(froth.CheckpointError):
        froth.Simulation.load(bad)
    with pytest.raises(froth.SceneError, match="problem"):
        froth.load_scene(tiny, [("liquid.particle_radius", "-1 mm")])


def test_state_read_is_what_the_engine_holds(tiny):
    sim = froth.Simulation(tiny, threads=1)
    sim.advance(0.05)
    w = sim.world
    assert sim.liquid.n == w.n_liquid == 27
    np.testing.assert_array_equal(sim.liquid.positions, w.column("liquid", "x"))
    np.testing.assert_array_equal(sim.liquid.velocities, w.column("liquid", "v"))
    np.testing.assert_array_equal(sim.liquid.ids, w.column("liquid", "id"))
    np.testing.assert_array_equal(sim.liquid.gas, w.column("liquid", "gas"))
    np.testing.assert_array_equal(sim.liquid.densities, w.column("liquid", "density"))
    np.testing.assert_array_equal(sim.liquid.pressures, w.column("liquid", "pressure"))
    assert sim.bubbles.n == w.n_bubbles > 0
    np.testing.assert_array_equal(sim.bubbles.positions, w.column("bubbles", "x"))
    np.testing.assert_array_equal(sim.bubbles.radii, w.column("bubbles", "radius"))
    np.testing.assert_array_equal(sim.bubbles.dry, w.column("bubbles", "dry"))
    np.testing.assert_array_equal(sim.bubbles.ages, w.column("bubbles", "age"))
    np.testing.assert_array_equal(sim.bubbles.gas, w.column("bubbles", "gas"))
    assert sim.liquid.positions.shape == (27, 3) and sim.liquid.ids.dtype == np.uint64
    assert len(set(sim.bubbles.ids.tolist())) == sim.bubbles.n
    assert 0.002 <= sim.bubbles.radii.min() and sim.bubbles.radii.max() <= 0.0031
    # Arrays are copies: changing one changes nothing in the engine.
    x = sim.liquid.positions
    x[:] = 0.0
    assert np.abs(sim.liquid.positions).sum() > 0
    g = sim.gas
    assert g["total"] == pytest.approx(g["initial"] + g["emitted"], rel=1e-9)
    (name, pos, rot), = sim.solids
    np.testing.assert_array_equal(pos, [0, 0, 0])
    np.testing.assert_array_equal(rot, [0, 0, 0, 1])


def test_written_velocities_and_gas_take_effect_on_the_next_step(tmp_path):
    """A free block's momentum changes only by gravity: velocities set to (0.2, 0, 0) m/s give
    a mean x velocity of exactly 0.2 m/s after a step, and its centre moves by 0.2 m/s x dt.
    Doubled gas doubles the dissolved gas and keeps the budget."""
    p = tmp_path / "free.toml"
    p.write_text(FREE_BLOCK)
    sim = froth.Simulation(p)
    n = sim.liquid.n
    assert n == 216
    x0 = sim.liquid.positions.mean(axis=0)
    sim.liquid.velocities = np.tile([0.2, 0.0, 0.0], (n, 1))
    np.testing.assert_array_equal(sim.liquid.velocities, np.tile([0.2, 0.0, 0.0], (n, 1)))
    dt = sim.step(1e-3)
    v = sim.liquid.velocities.mean(axis=0)
    assert v[0] == pytest.approx(0.2, abs=1e-9)
    assert v[2] == pytest.approx(-9.81 * dt, rel=1e-6)
    assert sim.liquid.positions.mean(axis=0)[0] - x0[0] == pytest.approx(0.2 * dt, rel=1e-6)
    g0 = sim.gas
    sim.liquid.gas = sim.liquid.gas * 2.0 + 0.1
    sim.step(1e-3)
    g1 = sim.gas
    assert g1["dissolved"] == pytest.approx(2.0 * g0["dissolved"] + 0.1 * n * sim.world.particle_mass / sim.world.rest_density,
                                            rel=1e-9)
    assert g1["total"] == pytest.approx(g1["initial"] + g1["emitted"], rel=1e-12)
    # The engine's guards hold for written values.
    with pytest.raises(froth.ArgumentError, match=r"one per liquid particle \(216\)"):
        sim.liquid.velocities = np.zeros((n - 1, 3))
    with pytest.raises(froth.ArgumentError, match="guard's limit"):
        sim.liquid.velocities = np.full((n, 3), 1e6)
    with pytest.raises(froth.ArgumentError, match=r"shape \(216, 2\)"):
        sim.liquid.velocities = np.zeros((n, 2))
    with pytest.raises(froth.ArgumentError, match="at least 0"):
        sim.liquid.gas = np.full(n, -1.0)
    with pytest.raises(froth.ArgumentError, match="at least 0"):
        sim.liquid.gas = np.full(n, math.nan)


def test_frames_and_run_step_frame_by_frame(tiny):
    sim = froth.Simulation(tiny)
    seen = [(k, sim.time) for k in sim.frames(until=0.05)]
    assert [k for k, _ in seen] == [0, 1]
    assert seen[1][1] == pytest.approx(0.05, abs=1e-12)
    calls = []
    n = sim.run(on_frame=lambda s, k: calls.append((k, round(s.time, 9), s.bubbles.n)))
    assert n == 2 and [c[0] for c in calls] == [1, 2]
    assert calls[-1][1] == pytest.approx(0.1)


def test_run_from_python_writes_what_froth_run_writes(tmp_path, tiny):
    rc, _, err = froth_cmd("run", tiny, "--out", tmp_path / "cli", "--quiet", "--threads", "1")
    assert rc == 0, err
    frames = []
    res = froth.Simulation(tiny, threads=2).run(out=tmp_path / "api", on_frame=lambda s, k: frames.append(k))
    assert res.frames_written == 3 and frames == [0, 1, 2]
    for name in ("scene.toml", "liquid_00002.ply", "bubbles_00002.ply", "liquid_00002.vtu", "bubbles.pvd"):
        assert (tmp_path / "api" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    sim = froth.Simulation(tiny)
    sim.step()
    with pytest.raises(froth.ArgumentError, match="starts at time 0"):
        sim.run(out=tmp_path / "late")
    with pytest.raises(froth.ArgumentError, match="simulation.end_time"):
        froth.Simulation(tiny).run(until=0.05, out=tmp_path / "short")


def test_a_saved_simulation_resumes_exactly(tmp_path, tiny):
    a = froth.Simulation(tiny)
    a.advance(0.04)
    a.save(tmp_path / "s.ckpt")
    b = froth.Simulation.load(tmp_path / "s.ckpt")
    assert b.time == a.time and b.scene.to_toml() == a.scene.to_toml()
    a.advance(0.1)
    b.advance(0.1)
    np.testing.assert_array_equal(a.liquid.positions, b.liquid.positions)
    np.testing.assert_array_equal(a.bubbles.radii, b.bubbles.radii)
    assert isinstance(b.scene, froth.Scene) and b.scene.get("simulation.fps") == 20
