"""`froth verify RUN_DIR`: a whole run directory verifies clean (exit 0); each kind of damage is
one line naming the file and what is wrong (exit 2)."""

import csv
import io

import pytest

from conftest import froth_cmd, froth_main


def verify(run):
    rc, out, err = froth_main("verify", run)
    assert "Traceback" not in out + err, err
    return rc, out.splitlines()


def test_a_whole_run_verifies_clean(tiny_run):
    rc, out, err = froth_cmd("verify", tiny_run)
    assert rc == 0 and out.strip() == f"{tiny_run}: ok", (out, err)


def test_a_run_with_surfaces_renders_plots_and_video_verifies_clean(copy_run):
    run = copy_run()
    assert froth_main("surface", run, "--quiet")[0] == 0
    assert froth_main("render", run, "--size", "16", "--spp", "1", "--layers", "liquid", "--quiet")[0] == 0
    assert froth_main("video", run, "--layer", "liquid")[0] == 0
    assert froth_main("plot", run, "--times", "0.1")[0] == 0
    assert verify(run) == (0, [f"{run}: ok"])


def edit_stats(run, frame, **values):
    p = run / "stats.csv"
    rows = list(csv.DictReader(p.open()))
    for k, v in values.items():
        rows[frame][k] = v
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    p.write_text(buf.getvalue())


def test_deleted_frame_is_reported(copy_run):
    run = copy_run()
    (run / "liquid_00001.ply").unlink()
    assert verify(run) == (2, [f"{run}: frame missing: liquid_00001.ply (the run has frames 0 to 2)"])


def test_a_frame_deleted_in_every_format_is_a_gap_and_its_stats_row_has_no_frame(copy_run):
    run = copy_run()
    for name in ("liquid_00001.ply", "liquid_00001.vtu", "bubbles_00001.ply", "bubbles_00001.vtu"):
        (run / name).unlink()
    rc, lines = verify(run)
    assert rc == 2
    assert f"{run}: frame missing: liquid_00001.ply (the run has frames 0 to 2)" in lines
    assert f"{run}: frame missing: bubbles_00001.vtu (the run has frames 0 to 2)" in lines
    assert f"{run / 'liquid.pvd'}: lists liquid_00001.vtu, which is not there" in lines
    assert f"{run / 'stats.csv'}: rows for frame 1, which is not there" in lines


def test_truncated_frame_is_reported(copy_run):
    run = copy_run()
    p = run / "bubbles_00002.ply"
    p.write_bytes(p.read_bytes()[:-7])
    rc, lines = verify(run)
    assert rc == 2 and len(lines) == 1
    assert lines[0].startswith(f"{p}: shorter than its header says") and "truncated" in lines[0]


def test_truncated_vtu_frame_is_reported(copy_run):
    run = copy_run()
    p = run / "liquid_00002.vtu"
    p.write_bytes(p.read_bytes()[:1500])
    rc, lines = verify(run)
    assert rc == 2 and len(lines) == 1 and lines[0].startswith(f"{p}: not VTK XML"), lines


def test_vtu_with_another_point_count_is_reported(copy_run):
    run = copy_run()
    p = run / "liquid_00002.vtu"
    p.write_text(p.read_text().replace('NumberOfPoints="27"', 'NumberOfPoints="26"', 1))
    assert verify(run) == (2, [f"{p}: array Points: 81 values, 26 points of 3 components need 78"])


def test_edited_stats_row_is_reported(copy_run):
    run = copy_run()
    edit_stats(run, 1, n_liquid="26")
    assert verify(run) == (2, [f"{run / 'stats.csv'}: row 2 (frame 1): n_liquid 26, liquid_00001.ply has 27 particles"])


def test_edited_bubble_counts_and_gas_budget_are_reported(copy_run):
    run = copy_run()
    st = list(csv.DictReader((run / "stats.csv").open()))
    wet, dry = int(st[2]["n_bubbles_wet"]), int(st[2]["n_bubbles_dry"])
    edit_stats(run, 2, n_bubbles_wet=str(wet + 1), gas_total="1.5e-06")
    rc, lines = verify(run)
    row = f"{run / 'stats.csv'}: row 3 (frame 2)"
    assert rc == 2 and lines == [
        f"{row}: n_bubbles_wet + n_bubbles_dry = {wet + dry + 1}, bubbles_00002.ply has {wet + dry} bubbles",
        f"{row}: gas_total 1.500000000000e-06 m^3 and gas_expected {float(st[2]['gas_expected']):.12e} m^3 differ by more than 1e-09 of the gas",
        # The checkpoint written after frame 2 holds the bubbles the frame has, not the edited count.
        f"{run / 'checkpoints' / 'frame_00002.ckpt'}: {wet + dry} bubbles, stats.csv row 3 has {wet + dry + 1}",
    ], lines


def test_edited_dry_count_and_time_are_reported(copy_run):
    run = copy_run()
    st = list(csv.DictReader((run / "stats.csv").open()))
    wet, dry = int(st[2]["n_bubbles_wet"]), int(st[2]["n_bubbles_dry"])
    edit_stats(run, 2, n_bubbles_wet=str(wet + 1), n_bubbles_dry=str(dry - 1))
    edit_stats(run, 1, time="0.0500001")
    rc, lines = verify(run)
    assert rc == 2 and lines == [
        f"{run / 'stats.csv'}: row 2 (frame 1): time 0.0500001 s, liquid.pvd has 0.050000000 s",
        f"{run / 'stats.csv'}: row 3 (frame 2): n_bubbles_dry {dry - 1}, bubbles_00002.ply has {dry} dry",
    ], lines


def test_extra_stats_row_is_reported(copy_run):
    run = copy_run()
    p = run / "stats.csv"
    lines = p.read_text().splitlines()
    p.write_text("\n".join(lines + ["3" + lines[-1][1:].replace("0.1,", "0.15,", 1)]) + "\n")
    assert verify(run) == (2, [f"{p}: rows for frame 3, which is not there"])


def test_stats_rows_out_of_order_and_missing_columns_are_reported(copy_run):
    run = copy_run()
    p = run / "stats.csv"
    rows = list(csv.reader(p.open()))
    rows[1], rows[2] = rows[2], rows[1]
    rows = [r[:-1] for r in rows]  # no max_bubble_d
    p.write_text("\n".join(",".join(r) for r in rows) + "\n")
    rc, lines = verify(run)
    assert rc == 2
    assert lines[:3] == [f"{p}: no column max_bubble_d",
                         f"{p}: row 1 is frame 1; the rows must be frames 0, 1, 2, ... in order",
                         f"{p}: row 2 (frame 0): time 0 s does not increase from 0.05 s"], lines


def test_missing_pvd_entry_is_reported(copy_run):
    run = copy_run()
    p = run / "bubbles.pvd"
    p.write_text("\n".join(l for l in p.read_text().splitlines() if "bubbles_00001.vtu" not in l) + "\n")
    assert verify(run) == (2, [f"{p}: does not list bubbles_00001.vtu"])


def test_missing_pvd_is_reported(copy_run):
    run = copy_run()
    (run / "liquid.pvd").unlink()
    assert verify(run) == (2, [f"{run / 'liquid.pvd'}: missing (the run wrote VTU frames)"])


def test_stray_partial_file_is_reported(copy_run):
    run = copy_run()
    (run / ".liquid_00003.ply.partial").write_bytes(b"half")
    (run / "render" / "composite").mkdir(parents=True)
    (run / "render" / "composite" / ".00000.png.partial").write_bytes(b"half")
    rc, lines = verify(run)
    tail = ": the temporary file of an unfinished write (a run or command stopped while writing it)"
    assert rc == 2 and lines == [f"{run / '.liquid_00003.ply.partial'}{tail}",
                                 f"{run / 'render' / 'composite' / '.00000.png.partial'}{tail}"], lines


def test_garbage_scene_toml_is_reported(copy_run):
    run = copy_run()
    (run / "scene.toml").write_bytes(b"garbage = [\n\x00\xff")
    rc, lines = verify(run)
    assert rc == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"{run / 'scene.toml'}: does not load: "), lines


def test_missing_scene_toml_is_reported(copy_run):
    run = copy_run()
    (run / "scene.toml").unlink()
    assert verify(run) == (2, [f"{run / 'scene.toml'}: missing (`froth run` writes the resolved scene there)"])


def test_surface_of_another_run_is_reported(copy_run):
    run = copy_run()
    assert froth_main("surface", run, "--quiet")[0] == 0
    (run / "surface_00002.ply").rename(run / "surface_00007.ply")
    assert verify(run) == (2, [f"{run / 'surface_00007.ply'}: no liquid frame 00007: a surface of another run "
                               "(`froth surface --force` remakes them)"])


def test_not_a_directory_is_exit_2(tmp_path):
    rc, out, err = froth_main("verify", tmp_path / "nope")
    assert rc == 2 and "no such run directory" in err and "Traceback" not in err


@pytest.mark.parametrize("check", ["check_scene", "check_frame_files", "check_numbering", "check_pvd", "check_stats",
                                   "check_surfaces", "check_partials"])
def test_checks_are_a_list_of_functions_of_a_run_dir(check, tiny_run):
    """One more check (a checkpoint check) is one more function in CHECKS."""
    from froth import verify as v

    assert getattr(v, check) in v.CHECKS
    assert getattr(v, check)(v.RunDir(tiny_run)) == []


def test_a_folder_that_holds_no_run_is_one_line_at_once(tmp_path):
    """`froth verify /` walked the whole file system looking for unfinished writes."""
    import time

    deep = tmp_path / "home"
    d = deep
    for i in range(200):
        d = d / f"d{i}"
    d.mkdir(parents=True)
    (d / ".x.partial").write_bytes(b"")
    t0 = time.perf_counter()
    assert verify(deep) == (2, [f"{deep}: not a froth run directory (no scene.toml, stats.csv or frames)"])
    rc, lines = verify("/")
    assert rc == 2 and lines == ["/: not a froth run directory (no scene.toml, stats.csv or frames)"]
    assert time.perf_counter() - t0 < 2.0


def test_unfinished_writes_in_folders_of_the_user_are_theirs(copy_run):
    run = copy_run()
    (run / "mine").mkdir()
    (run / "mine" / ".draft.partial").write_bytes(b"")
    assert verify(run) == (0, [f"{run}: ok"])


def test_vtu_without_its_cell_count_is_reported(copy_run):
    """A VTU frame must name its vertex cells: without NumberOfCells VTK and meshio refuse it
    (froth's empty frames lacked it)."""
    run = copy_run()
    p = run / "liquid_00002.vtu"
    p.write_text(p.read_text().replace(' NumberOfCells="27"', "", 1))
    assert verify(run) == (2, [f"{p}: NumberOfCells None: froth writes one vertex cell a point (27)"])
