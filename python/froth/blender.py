"""``froth blender RUN_DIR``: a run as a ready-to-render Blender scene (``bpy``, Blender as a
Python module), saved as a .blend.

The scene is built on the run's USD stage (``froth.usd``; made first when it is missing or
older than the run's frames), imported with Blender's own USD importer, so every frame streams
from the stage through Mesh Sequence Cache modifiers and Transform Cache constraints instead
of being copied into the .blend (2.7 MB for the 3 s ale preview, most of it the studio's
packed image, against its stage's 63 MB; keep the stage beside it). On top of the import:

- ``Surface``: the liquid's surface, with the look's beer: a dielectric at the liquid's index
  around its absorbing medium (``froth.render.LOOKS``);
- ``Bubbles``: a sphere instanced on every bubble by geometry nodes (Instance on Points,
  scaled by the ``radius`` attribute); the ``dry`` attribute splits them: the foam of the head
  (dry) in the look's foam material, the gas bubbles (wet) as gas in the liquid;
- the solids: glass (index 1.5) for glasses and containers, grey plastic for other bodies,
  moving as the run moved them;
- ``Liquid``: the particles, shown in the viewport only (the surface renders the liquid);
- the camera of the scene's first ``[[render.camera]]`` (or ``froth render``'s default view),
  the studio light of ``froth render`` as the world, and a soft key light above;
- the frame range and frame rate of the run; Cycles at ``froth render``'s final settings.

``--render FRAME`` renders one frame of it with Cycles to ``blender_NNNNN.png`` beside the
.blend. The objects carry froth's names, so a script can find them.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from froth.frames import RunDirError, frame_numbers, run_scene

BLEND_NAME = "scene.blend"
SPHERE_SUBDIVISIONS = 2  # an icosphere of 80 faces: round at a bubble's size on screen


def _stage(run_dir: Path, progress: bool) -> Path:
    """The run's USD stage, exported anew when missing or older than any frame file."""
    from froth.frames import STAGE_NAME
    from froth.usd import export_usd

    stage = run_dir / STAGE_NAME
    newest = max((p.stat().st_mtime for p in run_dir.glob("*_[0-9][0-9][0-9][0-9][0-9].ply")), default=0.0)
    if not stage.is_file() or stage.stat().st_mtime < newest:
        export_usd(run_dir, stage, progress=progress)
    return stage


def _instancer(bpy, gas, foam):
    """Geometry nodes: a unit icosphere on every point, scaled by its `radius`; points whose
    `dry` attribute is set get `foam`, the others `gas`."""
    ng = bpy.data.node_groups.new("froth bubbles", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    n, link = ng.nodes, ng.links.new
    gin, gout = n.new("NodeGroupInput"), n.new("NodeGroupOutput")
    dry = n.new("GeometryNodeInputNamedAttribute")
    dry.data_type = "BOOLEAN"
    dry.inputs["Name"].default_value = "dry"
    radius = n.new("GeometryNodeInputNamedAttribute")
    radius.data_type = "FLOAT"
    radius.inputs["Name"].default_value = "radius"
    split = n.new("GeometryNodeSeparateGeometry")
    split.domain = "POINT"
    link(gin.outputs[0], split.inputs["Geometry"])
    link(dry.outputs["Attribute"], split.inputs["Selection"])
    sphere = n.new("GeometryNodeMeshIcoSphere")
    sphere.inputs["Radius"].default_value = 1.0
    sphere.inputs["Subdivisions"].default_value = SPHERE_SUBDIVISIONS
    smooth = n.new("GeometryNodeSetShadeSmooth")
    link(sphere.outputs["Mesh"], smooth.inputs["Geometry"])
    join = n.new("GeometryNodeJoinGeometry")
    for output, material in ((split.outputs["Selection"], foam), (split.outputs["Inverted"], gas)):
        inst = n.new("GeometryNodeInstanceOnPoints")
        link(output, inst.inputs["Points"])
        link(smooth.outputs["Geometry"], inst.inputs["Instance"])
        link(radius.outputs["Attribute"], inst.inputs["Scale"])
        mat = n.new("GeometryNodeSetMaterial")
        mat.inputs["Material"].default_value = material
        link(inst.outputs["Instances"], mat.inputs["Geometry"])
        link(mat.outputs["Geometry"], join.inputs["Geometry"])
    link(join.outputs["Geometry"], gout.inputs[0])
    return ng


def build_blend(run_dir: str | os.PathLike, out: str | os.PathLike | None = None, render: int | None = None,
                camera: str | None = None, look: str | None = None, size: str | int | tuple[int, int] | None = None,
                spp: int = 16, progress: bool = True) -> tuple[Path, Path | None]:
    """Builds the Blender scene of the run in `run_dir` and saves it to `out` (default
    RUN_DIR/scene.blend); with `render`, renders that frame with Cycles (at `size`: WxH pixels,
    or N for the longer side of a 4:5 portrait, default 480; `spp` samples) to
    blender_NNNNN.png beside it. `camera`: a `[[render.camera]]` by name (default the first);
    `look`: the materials (default the scene's). Returns the .blend's path and the image's (or
    None)."""
    from froth import cycles
    from froth.render import IOR_GAS, IOR_GLASS, LOOKS, RenderError, parse_size, scene_camera

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    frames = frame_numbers(run_dir, "liquid", "ply")
    if not frames:
        raise RunDirError(f"{run_dir}: no liquid_NNNNN.ply frames (run the scene with \"ply\" in output.formats)")
    if render is not None and render not in frames:
        raise RunDirError(f"--render {render}: the run has frames {frames[0]} to {frames[-1]}")
    out = Path(out) if out is not None else run_dir / BLEND_NAME
    if out.suffix != ".blend":
        raise RunDirError(f"--out {out}: a Blender file's name ends in .blend")
    scene = run_scene(run_dir)
    look_name = look or scene.look
    if look_name not in LOOKS:
        raise RunDirError(f"--look {look_name}: allowed {', '.join(LOOKS)}")
    lk = LOOKS[look_name]
    stage = _stage(run_dir, progress)
    meshes = scene.solid_meshes(0.0, 16)
    wh = parse_size(size) or 480
    w, h = wh if isinstance(wh, tuple) else (round(0.8 * wh), wh)
    cam = scene_camera(scene, meshes, camera, w / h)
    bpy = cycles._bpy()
    with cycles._quiet() as log:
        sc = cycles._settings(bpy, (w, h), spp, 48, 0, denoise=True, accurate=False)
        cycles._clear(bpy)
        try:
            bpy.ops.wm.usd_import(filepath=str(stage.resolve()), set_frame_range=True, import_usd_preview=False)
            err = None
        except RuntimeError as e:
            err = e
    if err is not None:
        raise RenderError(f"Blender could not import {stage}: {err} ({log.tail()})") from None
    fps = float(scene.fps)
    sc.render.fps = max(1, round(fps))
    sc.render.fps_base = sc.render.fps / fps
    sc.frame_start, sc.frame_end = frames[0], frames[-1]
    sc.render.use_persistent_data = False
    obs = bpy.data.objects
    if "Surface" in obs:
        obs["Surface"].data.materials.append(cycles._glass(bpy, "beer", lk.ior, lk.absorption))
    if "Bubbles" in obs:
        gas = cycles._glass(bpy, "gas", IOR_GAS / lk.ior) if lk.in_liquid == "gas" else cycles._diffuse(bpy, "cream", lk.foam)
        foam = cycles._foam(bpy, "foam", lk.foam, True)
        mod = obs["Bubbles"].modifiers.new("froth bubbles", "NODES")
        mod.node_group = _instancer(bpy, gas, foam)
    if "Liquid" in obs:
        obs["Liquid"].hide_render = True
    kinds = {name: kind for name, kind, _, _ in meshes}
    for name, kind in kinds.items():
        ob = next((o for o in obs if o.type == "MESH" and o.name.split(".")[0] == name), None)
        if ob is None:
            continue
        if kind in ("glass", "container"):
            ob.data.materials.append(cycles._glass(bpy, f"glass {name}", IOR_GLASS))
        else:
            m, nt, mo = cycles._material(bpy, f"plastic {name}")
            pb = nt.nodes.new("ShaderNodeBsdfPrincipled")
            pb.inputs["Base Color"].default_value = (0.55, 0.56, 0.58, 1.0)
            pb.inputs["Roughness"].default_value = 0.3
            nt.links.new(pb.outputs[0], mo.inputs["Surface"])
            ob.data.materials.append(m)
    cycles._camera(bpy, cam)
    # A soft key light above the camera's target, a metre up: the studio world alone leaves
    # the head's top flat.
    light = bpy.data.lights.new("key", "AREA")
    light.energy, light.size = 60.0, 0.5
    key = bpy.data.objects.new("key", light)
    key.location = (float(cam.target[0]), float(cam.target[1]) - 0.3, float(cam.target[2]) + 1.0)
    sc.collection.objects.link(key)
    sc.cycles.use_light_tree = True
    sc.frame_set(render if render is not None else frames[-1])
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.stem}.partial.blend")
    with cycles._quiet() as log:
        try:
            bpy.ops.wm.save_as_mainfile(filepath=str(partial), check_existing=False, compress=False)
            err = None
        except RuntimeError as e:
            err = e
    if err is not None or not partial.is_file():
        raise OSError(f"cannot write {out}: Blender could not save it ({err or log.tail()})")
    os.replace(partial, out)
    image = None
    if render is not None:
        image = out.parent / f"blender_{render:05d}.png"
        with tempfile.TemporaryDirectory() as tmp:
            cycles.render_still(bpy, image, Path(tmp) / "frame.png", (w, h))
    return out, image


def blend_summary(path: str | os.PathLike) -> dict:
    """What a .blend froth made holds, at its current frame: its objects by name (type,
    modifiers, whether they render, their points, faces and the instances they make), the
    frame range and rate, and the camera; read with bpy."""
    from froth import cycles

    bpy = cycles._bpy()
    with cycles._quiet():
        bpy.ops.wm.open_mainfile(filepath=str(path))
    sc = bpy.context.scene
    dg = bpy.context.evaluated_depsgraph_get()
    objects = {}
    for o in bpy.data.objects:
        e = o.evaluated_get(dg)
        entry = {"type": o.type, "modifiers": [m.type for m in o.modifiers], "render": not o.hide_render}
        if o.type == "POINTCLOUD":
            entry["points"] = len(e.data.points)
        elif o.type == "MESH":
            entry["faces"] = len(e.data.polygons)
        objects[o.name] = entry
    for inst in dg.object_instances:
        if inst.is_instance and inst.parent is not None:
            entry = objects.get(inst.parent.original.name)
            if entry is not None:
                entry["instances"] = entry.get("instances", 0) + 1
    return {"objects": objects, "frame_start": sc.frame_start, "frame_end": sc.frame_end, "frame": sc.frame_current,
            "fps": sc.render.fps / sc.render.fps_base, "camera": sc.camera.name if sc.camera else None,
            "engine": sc.render.engine}
