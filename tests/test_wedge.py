"""`froth wedge`: a parameter wedge on a Dask LocalCluster the test starts on 127.0.0.1 (two
worker processes), bounded in time and shut down after. Every variant is present with the
frames a one-by-one `froth run` writes, byte for byte; a variant made to fail (a WCSPH liquid
at a speed of sound of 0.01 m/s collapses) is reported while the others finish; a re-run
skips what is done; wedge.csv and the contact sheet are written and readable."""

import csv
import json

import pytest

from conftest import TINY_RUN, froth_cmd

distributed = pytest.importorskip("distributed")

FIXED = [("liquid.pressure.solver", "wcsph"), ("simulation.end_time", "0.1")]
VARY = {"bubbles.restitution": [0.3, 0.6], "liquid.pressure.speed_of_sound": ["50", "0.01"]}


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as lc:
        with Client(lc, timeout="60s") as client:
            yield client


@pytest.fixture(scope="module")
def swept(tmp_path_factory, cluster):
    import froth

    d = tmp_path_factory.mktemp("wedge")
    scene = d / "tiny.toml"
    scene.write_text(TINY_RUN)
    out = d / "sweep"
    table = froth.wedge(scene, vary=VARY, out=out, sets=FIXED, client=cluster, threads_per_run=1, progress=False,
                        timeout=300)
    return scene, out, table


def rows_of(table):
    return table.to_dict("records") if hasattr(table, "to_dict") else table


def test_every_variant_is_present_and_equals_its_run_one_by_one(swept, tmp_path):
    scene, out, table = swept
    rows = {r["variant"]: r for r in rows_of(table)}
    assert sorted(rows) == ["restitution-0.3_speed_of_sound-0.01", "restitution-0.3_speed_of_sound-50",
                            "restitution-0.6_speed_of_sound-0.01", "restitution-0.6_speed_of_sound-50"]
    for r in (0.3, 0.6):
        name = f"restitution-{r}_speed_of_sound-50"
        assert rows[name]["status"] == "done" and rows[name]["bubbles_created"] > 0
        one = tmp_path / name
        rc, _, err = froth_cmd("run", scene, "--out", one, "--quiet", "--threads", "2",
                               *[a for k, v in FIXED + [("bubbles.restitution", str(r)),
                                                      ("liquid.pressure.speed_of_sound", "50")] for a in ("--set", f"{k}={v}")])
        assert rc == 0, err
        for f in ("scene.toml", "liquid_00002.ply", "bubbles_00002.ply", "bubbles_00001.vtu"):
            assert (out / name / f).read_bytes() == (one / f).read_bytes(), (name, f)


def test_a_failing_variant_is_reported_while_the_others_finish(swept):
    _, out, table = swept
    rows = {r["variant"]: r for r in rows_of(table)}
    for r in (0.3, 0.6):
        bad = rows[f"restitution-{r}_speed_of_sound-0.01"]
        assert bad["status"] == "diverged"
        assert "speed_of_sound" in bad["error"] or "diverged" in bad["error"]
        assert not (out / bad["variant"] / "wedge.json").exists()


def test_wedge_csv_and_the_contact_sheet_are_written(swept):
    from PIL import Image

    _, out, _ = swept
    with (out / "wedge.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    assert list(rows[0])[:3] == ["variant", "bubbles.restitution", "liquid.pressure.speed_of_sound"]
    assert {r["status"] for r in rows} == {"done", "diverged"}
    done = [r for r in rows if r["status"] == "done"]
    assert all(int(r["bubbles_created"]) > 0 and float(r["wall_s"]) > 0 for r in done)
    with Image.open(out / "contact_sheet.png") as im:
        assert im.size == (2 * 320, im.size[1]) and im.size[1] > 100  # the two finished variants
    for fig in ("bubbles_created", "head_height", "gas_released", "wall_s"):
        with Image.open(out / f"wedge_{fig}.png") as im:
            assert im.size[0] > 300


def test_a_rerun_skips_what_is_done(swept, cluster):
    import froth

    scene, out, _ = swept
    stamps = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("*/wedge.json")}
    assert len(stamps) == 2
    table = rows_of(froth.wedge(scene, vary=VARY, out=out, sets=FIXED, client=cluster, threads_per_run=1,
                                progress=False, timeout=300))
    assert {p.parent.name: p.stat().st_mtime_ns for p in out.glob("*/wedge.json")} == stamps
    assert sorted(r["status"] for r in table) == ["diverged", "diverged", "done", "done"]


def test_bad_variations_are_refused_before_anything_runs(tmp_path):
    scene = tmp_path / "tiny.toml"
    scene.write_text(TINY_RUN)
    rc, _, err = froth_cmd("wedge", scene, "--vary", "bubbles.restitution=0.3,2", "--out", tmp_path / "w")
    assert rc == 2 and "variant restitution-2" in err and "out of range" in err, err
    assert not (tmp_path / "w").exists() or not any((tmp_path / "w").iterdir())
    rc, _, err = froth_cmd("wedge", scene, "--vary", "bubbles.restitution", "--out", tmp_path / "w")
    assert rc == 2 and "NAME=V1,V2" in err
    rc, _, err = froth_cmd("wedge", scene, "--out", tmp_path / "w")
    assert rc == 2 and "--vary" in err


def test_an_interrupted_variant_resumes_from_its_checkpoint(swept, cluster, tmp_path):
    """A variant stopped after frame 0 (its later frames and checkpoints gone, as a killed run
    leaves it) resumes there: frame 0 is kept as it was, the rest comes back byte for byte."""
    import shutil

    import froth

    scene, out, _ = swept
    work = tmp_path / "sweep"
    shutil.copytree(out, work)
    v = work / "restitution-0.3_speed_of_sound-50"
    whole = {p.name: p.read_bytes() for p in v.glob("*_0000[12].*")}
    assert len(whole) >= 4
    for p in list(v.glob("*_0000[12].*")) + [v / "wedge.json", v / "checkpoints" / "frame_00002.ckpt"]:
        p.unlink()
    first = (v / "liquid_00000.ply").stat().st_mtime_ns
    rows = {r["variant"]: r for r in rows_of(froth.wedge(scene, vary=VARY, out=work, sets=FIXED, client=cluster,
                                                          threads_per_run=1, progress=False, timeout=300))}
    assert rows[v.name]["status"] == "done"
    assert (v / "liquid_00000.ply").stat().st_mtime_ns == first  # resumed, not run again
    assert {p.name: p.read_bytes() for p in v.glob("*_0000[12].*")} == whole


def test_gathered_variants_come_back_through_dask(swept, cluster, tmp_path):
    """With `gather`, a variant runs in its worker's own scratch folder and its files come back
    through Dask: the same files as the shared-filesystem run."""
    import froth

    scene, out, _ = swept
    rows = rows_of(froth.wedge(scene, vary={"bubbles.restitution": [0.3]}, out=tmp_path / "g",
                               sets=FIXED + [("liquid.pressure.speed_of_sound", "50")], client=cluster,
                               threads_per_run=1, progress=False, gather=True, timeout=300))
    assert [r["status"] for r in rows] == ["done"]
    got = tmp_path / "g" / "restitution-0.3"
    assert (got / "wedge.json").is_file()
    for f in ("scene.toml", "liquid_00002.ply", "bubbles_00002.ply"):
        assert (got / f).read_bytes() == (out / "restitution-0.3_speed_of_sound-50" / f).read_bytes(), f


def test_a_wedge_of_a_scene_without_bubbles_finishes(cluster, tmp_path, recwarn):
    # The dam break has no [bubbles]: its head is not 0 (no head) but unknown, null in
    # wedge.json and an empty cell in wedge.csv, and such a figure does not fail the variant
    # (wedge.json is strict JSON: a nan there would).
    import froth

    out = tmp_path / "dam"
    table = rows_of(froth.wedge("dambreak", vary={"liquid.viscosity.kinematic": ["1e-6", "2e-6"]}, out=out,
                                preview=True, until=0.04, client=cluster, threads_per_run=1, progress=False,
                                timeout=300))
    assert [r["status"] for r in table] == ["done", "done"], table
    for r in table:
        assert r["bubbles_created"] == 0
        assert r["head_height"] is None or r["head_height"] != r["head_height"]  # None, or pandas' nan
        assert json.loads((out / r["variant"] / "wedge.json").read_text())["head_height"] is None
    with (out / "wedge.csv").open() as f:
        assert [row["head_height"] for row in csv.DictReader(f)] == ["", ""]
    # Its contact sheet's bubble plots say "no bubbles": no empty legend and its warning.
    assert not [w for w in recwarn.list if "legend" in str(w.message)], [str(w.message) for w in recwarn.list]


def test_the_head_figure_is_the_foam_layer_froth_measure_finds(early_ale):
    # Regression: wedge.csv's head was the span of every dry bubble (stats.csv's head_bottom
    # and head_top): 179 mm at 0.3 s into the ale's pour, over the mug's 165 mm rim, from
    # bubbles on the floor to a splash. It is now the foam layer `froth measure` finds.
    from froth import reproduction as R
    from froth.wedge import _summary

    h = R.head(early_ale)
    assert h["height"][-1] > 0
    got = _summary(early_ale)["head_height"]
    assert got == h["height"][-1]
    rim, _ = R.glass_rim(early_ale)
    assert h["top"][-1] < rim
