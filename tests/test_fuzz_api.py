"""Fuzzed Python API: random arguments to every entry point of `froth._froth` end in a Python
exception of the documented kind or in a result, never in a panic, an abort or a hang.

The number of examples per test is FROTH_FUZZ_EXAMPLES (default 250; the tests below run 4x
that, over 1,000 in all). The documented long run:
    FROTH_FUZZ_EXAMPLES=2500 .venv/bin/python -m pytest -q tests/test_fuzz_api.py   # 10,000
"""

import math
import os

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import froth  # noqa: E402
from froth import _froth  # noqa: E402

EXAMPLES = int(os.environ.get("FROTH_FUZZ_EXAMPLES", "250"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)

# What the API may raise for bad arguments: its own errors and Python's for wrong types.
ALLOWED = (_froth.SceneError, _froth.SimulationError, _froth.CheckpointError, ValueError, TypeError, OverflowError, OSError)

SCENE = """
version = 1
name = "fuzz"
[simulation]
end_time = 0.05
[liquid]
particle_radius = 0.01
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.06, 0.06, 0.04]
gas = 0.2
[[solid]]
name = "tank"
shape = "container"
min = [0.0, 0.0, 0.0]
max = [0.06, 0.06, 0.1]
[bubbles]
[bubbles.nucleation]
site_density = "1 1/cm^2"
"""

floats = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0, 0.001, 0.03])
vectors = st.lists(floats, min_size=3, max_size=3)
text = st.text(max_size=40) | st.sampled_from(["liquid", "bubbles", "sites", "x", "radius", "density", "id", "gas", ""])


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    p = tmp_path_factory.mktemp("fuzz") / "fuzz.toml"
    p.write_text(SCENE)
    return _froth.load_scene(str(p))


def calls(f):
    """Runs f; returns its result or the allowed exception it raised."""
    try:
        return f()
    except ALLOWED as e:
        assert str(e), f"an exception without a message: {e!r}"
        return e


@FUZZ
@given(path=text, key=text, value=text, preview=st.booleans())
def test_load_scene_with_random_paths_and_overrides(path, key, value, preview):
    calls(lambda: _froth.load_scene(path, [(key, value)], preview))
    calls(lambda: _froth.load_scene(str(froth.scene_path("tank")), [(key, value)], preview))


@FUZZ
@given(threads=st.integers(min_value=-(2**70), max_value=2**70), seed=st.none() | st.integers(min_value=-(2**70), max_value=2**70))
def test_world_with_random_threads_and_seeds(scene, threads, seed):
    w = calls(lambda: _froth.World(scene, threads, seed))
    if isinstance(w, _froth.World):
        assert 1 <= w.threads <= (os.cpu_count() or 1)


@FUZZ
@given(steps=st.lists(floats, min_size=1, max_size=4))
def test_step_with_random_limits(scene, steps):
    w = _froth.World(scene, 1)
    for dt in steps:
        before = w.time
        r = calls(lambda: w.step(dt))
        if isinstance(r, float):
            assert r > 0 and w.time > before
        else:
            assert w.time == before, "a refused step changed the time"
            # Regression (found by this test): a step of 3.6e-30 s blew the pressure solve up;
            # limits below time_step.min (1e-6 s here) are refused.
            assert not (dt >= 1e-6), f"a limit of {dt} s was refused: {r}"


@FUZZ
@given(position=vectors, radius=floats, velocity=vectors, dry=st.booleans(), store=text, name=text)
def test_bubbles_and_columns_with_random_arguments(scene, position, radius, velocity, dry, store, name):
    w = _froth.World(scene, 1)
    r = calls(lambda: w.add_bubble(position, radius, velocity, dry))
    if isinstance(r, int):
        assert all(math.isfinite(c) for c in position) and radius > 0
    n = w.n_bubbles
    assert calls(lambda: w.step(0.002)) is not None
    assert w.n_bubbles >= 0 and w.n_bubbles <= n + 10_000
    calls(lambda: w.column(store, name))
    calls(lambda: w.columns(store))
