"""The engine module's type stubs match it, every public member says what it is (with units),
and paths may be given as `os.PathLike`."""

import inspect
import pydoc
import subprocess
import sys
from pathlib import Path

import pytest

import froth
from froth import _froth

ROOT = Path(__file__).resolve().parent.parent


def test_stubs_pass_mypy_stubtest():
    """`python -m mypy.stubtest froth._froth` reported 13 mismatches: no `__all__`, the
    world's arguments on `__init__` where the runtime takes them in `__new__`, no `@final`."""
    pytest.importorskip("mypy")
    p = subprocess.run([sys.executable, "-m", "mypy.stubtest", "froth._froth"], capture_output=True, text=True,
                       timeout=300, cwd=ROOT / "python")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    assert "Success" in p.stdout


def _public_members():
    for cname in ("Scene", "SolidSet", "World"):
        cls = getattr(_froth, cname)
        for name, member in vars(cls).items():
            if not name.startswith("_"):
                yield f"_froth.{cname}.{name}", member
    for name in _froth.__all__:
        obj = getattr(_froth, name)
        if callable(obj):
            yield f"_froth.{name}", obj


def test_every_public_member_has_a_docstring():
    """About 19 of the world's and the scene's members had none (`help(froth.World)` showed
    only their names)."""
    missing = [name for name, m in _public_members() if not (getattr(m, "__doc__", None) or "").strip()]
    assert missing == []


def test_quantities_name_their_units():
    """A float quantity of the world says its unit in brackets, or says it is a fraction or a
    count. Checked on the getters whose values carry a dimension."""
    dimensioned = ["time", "last_dt", "particle_mass", "particle_radius", "rest_density", "gas_dissolved",
                   "gas_emitted", "gas_removed", "gas_in_bubbles", "gas_at_sites", "gas_released", "gas_total",
                   "gas_initial"]
    for name in dimensioned:
        doc = getattr(_froth.World, name).__doc__
        assert "[" in doc and "]" in doc, (name, doc)


def test_help_shows_real_defaults():
    """`help(froth.World)` showed `velocity=Ellipsis` for add_bubble."""
    text = pydoc.render_doc(_froth.World, renderer=pydoc.plaintext)
    assert "Ellipsis" not in text
    assert "velocity=None" in str(inspect.signature(_froth.World.add_bubble))


def test_paths_may_be_path_objects(tmp_path):
    """`froth.load_scene(froth.scene_path("hydrostatic"))` raised TypeError: the path had to be
    wrapped in str()."""
    scene = froth.load_scene(froth.scene_path("hydrostatic"))
    assert scene.name == "hydrostatic"
    world = froth.World(scene)
    world.step(1e-4)
    ckpt = tmp_path / "w.ckpt"
    world.save(ckpt)
    assert froth.World.load(ckpt).time == world.time
    assert _froth.checkpoint_header(ckpt)["steps"] == 1
    written = world.write_frame(tmp_path, 0, ["ply"])
    assert [Path(w).name for w in written] == ["liquid_00000.ply"]
    _froth.write_atomic(tmp_path / "x.bin", b"abc")
    assert (tmp_path / "x.bin").read_bytes() == b"abc"


def test_the_python_api_is_documented():
    """Every public name of `froth` and every public member of its classes has a docstring."""
    missing = []
    for name in froth.__all__:
        obj = getattr(froth, name)
        if not (getattr(obj, "__doc__", None) or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and obj.__module__.startswith("froth."):
            for member, value in vars(obj).items():
                if member.startswith("_") or not (callable(value) or isinstance(value, (property, classmethod, staticmethod))):
                    continue
                fn = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                if not (getattr(fn, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{member}")
    assert missing == []
