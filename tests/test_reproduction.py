"""The paper's runs at preview resolution, checked for its qualitative claims with numbers
(docs/reproduction.md; the figures come from `froth.reproduction`, as `froth measure` prints
them). Each shipped preview runs once for the module (about a minute each here)."""

import json

import numpy as np
import pytest

from conftest import froth_cmd
from froth import reproduction as R


def _no_constant(name):
    raise ValueError(f"{name} in JSON: not valid JSON (undefined figures are null)")


@pytest.fixture(scope="module")
def previews(tmp_path_factory):
    root = tmp_path_factory.mktemp("previews")
    runs = {}

    def get(name, preset=None):
        key = name if preset is None else f"{name}-{preset}"
        if key not in runs:
            out = root / key
            sets = [] if preset is None else ["--set", f"preset={preset}"]
            rc, _, err = froth_cmd("run", name, "--preview", *sets, "--quiet", "--out", out, timeout=900)
            assert rc == 0, err
            runs[key] = out
        return runs[key]

    return get


def test_the_ale_nucleates_on_the_glass(previews):
    # Section 3.1: bubbles are born at sites on the solids. Every bubble a site released in the
    # last 5 ms sits on the glass: its centre one radius from the wall (it touches it), give or
    # take what it moved since (a rising bubble: about 1 mm in 5 ms at most).
    w = R.wall_nucleation(previews("ale"))
    assert w["count"] >= 100, w
    assert abs(w["median"] - w["radius"]) < 0.5e-3, w
    assert w["p90"] < w["radius"] + 1.0e-3, w


def test_the_ale_makes_bubbles_slower_after_the_pour(previews):
    # Section 3.2: "as the dissolved gas is used, the bubble generation rate slows". While the
    # pour runs, fresh beer keeps the wall layer supersaturated; after it the rate falls and
    # goes on falling. Measured at preview: 1,373 1/s during, 582 after (670, then 494).
    g = R.generation(previews("ale"))
    assert g["rate_during"] > 0
    assert g["rate_after"] < 0.6 * g["rate_during"], g
    assert g["after_last"] < 0.9 * g["after_first"], g
    # The pour's air stops with the pour.
    after = g["time"] > R.pour_window(previews("ale"))[1] + 0.1
    assert np.all(g["entrained"][after] == 0)


def test_the_ale_clears_from_the_bottom(previews):
    # Section 4: after the pour "most bubbles have now joined the head of the beer with a
    # dilute band of slower fine bubbles still rising in the upper third".
    c = R.clearing(previews("ale"))
    assert c["upper"] > 5 * c["lower"], c
    assert c["upper"] > 2 * c["middle"], c


def test_a_head_forms_and_the_stouts_reaches_the_lip(previews):
    # Section 4: the stout's pour "is continued for longer so that the glass fills completely
    # and a thicker head is formed all the way to the lip". Both heads are over 2 cm; the
    # ale's top stays a centimetre below the rim, the stout's reaches it. (Thicker with the
    # physical presets: not yet at 3.5 s, where both hold the pour's air; docs/reproduction.md,
    # "Where froth differs". With the paper's laws it is: the next test.)
    ale, stout = R.head(previews("ale")), R.head(previews("stout"))
    rim_ale, _ = R.glass_rim(previews("ale"))
    rim_stout, _ = R.glass_rim(previews("stout"))
    assert ale["height"][-1] > 0.02, ale["height"][-1]
    assert stout["height"][-1] > 0.02, stout["height"][-1]
    assert ale["top"][-1] < rim_ale - 0.005, ale["top"][-1]
    assert stout["top"][-1] > rim_stout - 0.003, stout["top"][-1]
    # And more slowly (the paper: "a slower growth of the head"): its foam at 2 s, while
    # both still pour, is less. Measured at preview: 59.7 mL against the ale's 70.6.
    at2 = {n: h["volume"][int(np.argmin(np.abs(h["time"] - 2.0)))] for n, h in (("ale", ale), ("stout", stout))}
    assert at2["stout"] < 0.95 * at2["ale"], at2


def test_with_the_papers_laws_the_stouts_head_is_the_thicker(previews):
    # Section 4: the stout's longer pour forms "a thicker head". With Table 1's laws
    # (`preset=paper`), whose head is nucleated gas alone, the longer pour brings more beer and
    # so more gas to the glass, and the stout's head ends thicker than the ale's, in height and
    # in foam. Measured at preview: 33.1 mm and 84 mL against the ale's 29.5 mm and 68 mL.
    ale, stout = R.head(previews("ale", "paper")), R.head(previews("stout", "paper"))
    assert ale["height"][-1] > 0.02, ale["height"][-1]
    assert stout["height"][-1] > 1.07 * ale["height"][-1], (stout["height"][-1], ale["height"][-1])
    assert stout["volume"][-1] > 1.1 * ale["volume"][-1], (stout["volume"][-1], ale["volume"][-1])


def test_the_overpour_runs_over_the_rim(previews):
    # Section 3.3: the head rises over the lip, breaks as it stretches over the edge and runs
    # down the outside of the glass.
    r = R.rim_crossing(previews("overpour"))
    assert r["above"].max() > 500, r["above"].max()
    assert r["outside"].max() > 500, r["outside"].max()
    assert r["first_over"] < 3.0, r["first_over"]
    assert np.nanmax(r["top"]) > r["rim"] + 0.01  # the highest dry bubble
    # Part of it stays on the glass's outside to the end, clinging to it (within 3 mm).
    # Measured at preview: 2,692 dry bubbles outside at most; at 4 s, 138 of 931 cling.
    assert r["clinging"][-1] > 0.04 * r["dry"][-1], (r["clinging"][-1], r["dry"][-1])


def test_the_tank_traps_a_cloud_under_the_object(previews):
    # Fig. 3: the dense cloud trapped under the moving square: more bubbles in the band below
    # it than in the same band beside it, once the plume has reached it.
    c = R.cloud_under(previews("tank"), "square")
    late = c["time"] >= 0.5
    ratio = c["ratio"][late]
    assert np.all(np.isfinite(ratio))
    assert np.median(ratio) > 1.5, ratio


def test_the_tanks_foam_thickens(previews):
    # Fig. 3 (c), (d): "the continuous supply of bubbles from the bottom leads to a steady
    # increase in the thickness of the foam". Measured at preview: 3.0, 43, 84 mL at 1, 1.5, 2 s.
    h = R.head(previews("tank"))
    at = {t: h["volume"][int(np.argmin(np.abs(h["time"] - t)))] for t in (1.0, 1.5, 2.0)}
    assert at[1.5] > 2 * at[1.0] > 0, at
    assert at[2.0] > 1.3 * at[1.5], at


def test_froth_measure_reads_every_preview(previews, tmp_path):
    # `froth measure` on the four previews: every figure docs/reproduction.md quotes is there,
    # and --json writes them as valid JSON (figures not defined as null).
    runs = [previews(n) for n in ("ale", "stout", "overpour", "tank")]
    out = tmp_path / "m.json"
    rc, text, err = froth_cmd("measure", *runs, "--json", out)
    assert rc == 0, err
    assert "Traceback" not in err and "Warning" not in err, err
    rows = json.loads(out.read_text(), parse_constant=_no_constant)
    assert [r["run"] for r in rows] == [str(r) for r in runs]
    ale, stout, over, tank = rows
    for key in ("nucleation_rate_during", "nucleation_rate_after", "plume_side_ratio", "plume_column_ratio", "wet_upper_third",
                "nucleation_wall_distance_p90", "head_height_at_2s", "foam_volume_at_2s"):
        assert ale[key] is not None, key
    assert over["foam_clinging_end"] > 0 and over["first_over_rim"] is not None
    assert tank["cloud_under_square_ratio_median"] > 1.5
    assert "head at the end" in text


@pytest.mark.parametrize("scene, until", [("ale", "0.2"), ("dambreak", "0.05"), ("tank", "0.1")])
def test_froth_measure_on_a_short_run(scene, until, tmp_path):
    # Mid-pour (dry bubbles on the glass's floor, below the lowest liquid), a run without
    # bubbles, and a tank before its plume reaches the object: figures or nan, never a traceback.
    run = tmp_path / scene
    rc, _, err = froth_cmd("run", scene, "--preview", "--until", until, "--out", run, "--quiet")
    assert rc == 0, err
    rc, text_measured, err = froth_cmd("measure", run, "--json", tmp_path / "m.json")
    assert rc == 0, err
    assert "Traceback" not in err and "Warning" not in err, err
    json.loads((tmp_path / "m.json").read_text(), parse_constant=_no_constant)
    rc, _, err = froth_cmd("plot", run, "--compare", tmp_path / "c.png")
    assert rc == 0, err
    assert (tmp_path / "c.png").stat().st_size > 1000
    if scene == "ale":
        # A scene file may spell a time with its unit: the figures are the same.
        path = run / "scene.toml"
        text = path.read_text()
        assert "\nstop = 1.8\n" in text
        path.write_text(text.replace("\nstop = 1.8\n", '\nstop = "1.8 s"\n'))
        rc, again, err = froth_cmd("measure", run)
        assert rc == 0, err
        assert again == text_measured, (again, text_measured)


def test_a_contact_sheet_lays_out_and_labels_its_images(tmp_path):
    from PIL import Image

    from froth.frames import RunDirError
    from froth.sheet import contact_sheet, main

    paths = []
    for i, colour in enumerate(["red", "green", "blue"]):
        p = tmp_path / f"{i}.png"
        Image.new("RGB", (64, 32), colour).save(p)
        paths.append(p)
    out = contact_sheet(paths, ["a", "b", "c"], tmp_path / "s.png", columns=2, width=100)
    im = Image.open(out).convert("RGB")
    # Two columns of 100 px; two rows of 50 px images with an 18 px label under each.
    assert im.size == (200, 2 * (50 + 18))
    assert im.getpixel((50, 25)) == (255, 0, 0) and im.getpixel((150, 25)) == (0, 128, 0)
    assert im.getpixel((50, 68 + 25)) == (0, 0, 255) and im.getpixel((150, 68 + 25)) == (255, 255, 255)
    bad = tmp_path / "bad.png"
    bad.write_text("not a picture")
    with pytest.raises(RunDirError, match="bad.png"):
        contact_sheet([bad], ["x"], tmp_path / "t.png", columns=1)
    assert main([str(tmp_path / "u.png"), f"{bad}=x"]) == 2


def _rewrite_bubbles(path, cols: dict) -> None:
    """Replaces a bubble frame's points with `cols` (name -> values; others 0), keeping its
    header's properties and types."""
    from froth.frames import _PLY_TYPES

    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    lines = data[:end].decode().splitlines()
    props = [(l.split()[2], _PLY_TYPES[l.split()[1]]) for l in lines if l.startswith("property")]
    n = len(next(iter(cols.values())))
    a = np.zeros(n, np.dtype(props))
    for name in a.dtype.names:
        a[name] = cols.get(name, 0)
    head = "\n".join(f"element vertex {n}" if l.startswith("element vertex") else l for l in lines) + "\n"
    path.write_bytes(head.encode() + a.tobytes())


def test_the_plume_column_counts_the_bubbles_under_the_stream(tmp_path):
    # `reproduction.plume`'s column: wet bubbles within PLUME_COLUMN of the stream's axis
    # against as near its mirror image across the glass. Four bubbles put by hand in a frame of
    # a pour: two under the stream (one of them dry, not counted), one across the glass, one
    # in neither column, on the far half.
    rc, _, err = froth_cmd("run", "ale", "--preview", "--until", "0.5", "--out", tmp_path / "run", "--quiet")
    assert rc == 0, err
    run = tmp_path / "run"
    stream = np.array(R._pour(run)["position"][:2], float)
    axis, _, _ = R._glass(run)
    across = 2 * axis - stream
    _rewrite_bubbles(run / "bubbles_00012.ply", {
        "x": np.array([stream[0], stream[0] + 0.01, across[0], axis[0] + 0.01]),
        "y": np.array([stream[1], stream[1], across[1], axis[1] + 0.03]),
        "z": np.full(4, 0.05), "id": np.arange(4), "radius": np.full(4, 5e-4),
        "dry": np.array([0, 1, 0, 0]), "age": np.ones(4), "gas": np.full(4, 1e-12), "site": np.full(4, -1)})
    p = R.plume(run)
    i = int(np.argmin(np.abs(p["time"] - 0.4)))
    assert abs(p["time"][i] - 0.4) < 1e-9, p["time"]
    assert (p["column"][i], p["mirror"][i], p["column_ratio"][i]) == (1, 1, 1.0), p
    assert (p["near"][i], p["far"][i]) == (1, 2), p
