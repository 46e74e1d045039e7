"""Blender's Cycles, froth's default renderer: the same frames, layers, looks and cameras as
``froth.render``'s Mitsuba 3 path, built as one Blender scene a frame through ``bpy``.

The scene of a frame, in Blender's units (metres, z up):
- the liquid's surface (the mesh ``froth.render.load_frame`` pulled out of the solids) as a
  Glass BSDF at the liquid's index around a Volume Absorption with the look's coefficients;
- the bubbles as Cycles' point clouds, true spheres of their radii (geometry nodes turn a
  vertex per bubble with a ``radius`` attribute into points): gas in liquid as glass at the
  ratio of the indices (gas over liquid), foam as a mix of a diffuse and a transparent film;
- the solids as glass (index 1.5) or grey plastic, the floor in the composite;
- the studio of ``froth.render.studio_radiance`` as the world's image;
- Cycles' own Open Image Denoise with albedo and normal passes when ``denoise``.
Each layer renders the objects it shows; the others are hidden from every kind of ray.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from froth.frames import write_atomic
from froth.render import IOR_GAS, IOR_GLASS, Camera, FrameData, Look, RenderError, studio_radiance
from froth.surface import read_mesh_ply

_BPY = None


class _Held:
    text = ""

    def tail(self) -> str:
        lines = self.text.strip().splitlines()
        return lines[-1] if lines else "nothing on its output"


@contextlib.contextmanager
def _quiet():
    """Holds back what Blender writes to stdout and stderr (a line per render tile and file)
    while it renders: froth shows its own progress. `tail()` gives the last line, for errors."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    held = _Held()
    # Both levels: Blender's C code writes to the descriptors, Python code in it (NumPy's
    # complaint) to sys.stdout and sys.stderr, which a caller may have replaced.
    py = io.StringIO()
    with tempfile.TemporaryFile() as f, contextlib.redirect_stdout(py), contextlib.redirect_stderr(py):
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield held
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            f.seek(0)
            held.text = f.read().decode(errors="replace") + py.getvalue()


def _bpy():
    """Blender as a module. Its audio library, built against NumPy 1, cannot load under NumPy 2
    and says so on stderr as bpy starts; froth renders no sound, so that start is made with
    stderr held back, and only shown if bpy itself fails to load."""
    global _BPY
    if _BPY is None:
        with _quiet() as log:
            try:
                import bpy

                err = None
            except ImportError as e:
                err = e
        if err is not None:
            raise RenderError(f"the Cycles renderer needs Blender's bpy 5.0.1, which needs Python 3.11 ({err}; {log.tail()}); "
                              "pip install 'froth[blender]', run scripts/setup.sh, or render with --renderer mitsuba") from None
        _BPY = bpy
    return _BPY


def check() -> None:
    """Fails with a RenderError, before any frame, when Cycles cannot run here."""
    _bpy()


def studio_rgb(d: np.ndarray) -> np.ndarray:
    """The studio's radiance (linear RGB) seen along unit directions `d` (..., 3), world z up,
    camera on -y looking at +y (``froth.render.studio_radiance``), with its two strip lights
    behind the glass, 35 degrees to either side of the view axis. (Mitsuba's map places its
    strips by its own lat-long frame; the two were not compared direction by direction.)"""
    elev = np.arcsin(np.clip(d[..., 2], -1.0, 1.0))
    az = np.arctan2(d[..., 0], d[..., 1])  # 0 along +y
    strips = [np.abs(az - math.radians(35)), np.abs(az + math.radians(35))]
    return np.repeat(studio_radiance(elev, strips)[..., None], 3, axis=-1).astype(np.float32)


def _world_image(bpy, width: int = 512):
    h = width // 2
    # Cycles' equirectangular map: u from azimuth atan2(y, x) = pi at u = 0 down to -pi at u = 1,
    # v from the nadir (bottom row, stored first) to the zenith.
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(h) + 0.5) / h
    U, V = np.meshgrid(u, v)
    phi = math.pi - 2 * math.pi * U
    elev = (V - 0.5) * math.pi
    d = np.stack([np.cos(elev) * np.cos(phi), np.cos(elev) * np.sin(phi), np.sin(elev)], axis=-1)
    rgb = studio_rgb(d)
    img = bpy.data.images.new("studio", width, h, alpha=True, float_buffer=True)
    px = np.concatenate([rgb, np.ones((h, width, 1), np.float32)], axis=-1)
    img.pixels.foreach_set(px.ravel())
    img.pack()
    return img


def _mesh(bpy, name: str, v: np.ndarray, t: np.ndarray, n: np.ndarray | None = None, smooth: bool = True):
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(v))
    me.vertices.foreach_set("co", np.asarray(v, np.float32).ravel())
    me.loops.add(3 * len(t))
    me.loops.foreach_set("vertex_index", np.asarray(t, np.int32).ravel())
    me.polygons.add(len(t))
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * len(t), 3, dtype=np.int32))
    me.polygons.foreach_set("use_smooth", np.full(len(t), smooth))
    me.update()
    if n is not None and len(n) == len(v):
        me.normals_split_custom_set_from_vertices(np.asarray(n, np.float32))
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def _face_attribute(ob, name: str, values: np.ndarray) -> None:
    """A float per triangle, for a shader to read (the Attribute node)."""
    a = ob.data.attributes.new(name, "FLOAT", "FACE")
    a.data.foreach_set("value", np.asarray(values, np.float32))


def _contact_switch(nt):
    """A value node, named "contact", that turns the shared interface on (1: liquid and glass
    in the picture) or off (0: a layer that shows one of them alone, which then has its own
    whole surface against air)."""
    v = nt.nodes.new("ShaderNodeValue")
    v.name = "contact"
    v.outputs[0].default_value = 1.0
    return v


def _set_contact(materials, on: bool) -> None:
    for m in materials:
        node = m.node_tree.nodes.get("contact")
        if node is not None:
            node.outputs[0].default_value = 1.0 if on else 0.0


def _liquid(bpy, name: str, ior: float, absorption):
    """The liquid: a dielectric at its index around its absorbing medium; where the surface
    lies against a solid (face attribute ``wall`` = 1, ``froth.contact``) it bends no ray and
    only marks where the medium begins, the solid's own surface there doing the refraction.
    One material for both, so a ray that enters the medium through one kind of face leaves
    it through the other (Cycles' volume stack pairs an exit with its entry by object and
    shader)."""
    m = _glass(bpy, name, ior, absorption)
    nt = m.node_tree
    out = nt.nodes["Material Output"]
    g = out.inputs["Surface"].links[0].from_node
    tr = nt.nodes.new("ShaderNodeBsdfTransparent")
    at = nt.nodes.new("ShaderNodeAttribute")
    at.attribute_type = "GEOMETRY"
    at.attribute_name = "wall"
    on = _contact_switch(nt)
    both = nt.nodes.new("ShaderNodeMath")
    both.operation = "MULTIPLY"
    nt.links.new(at.outputs["Fac"], both.inputs[0])
    nt.links.new(on.outputs[0], both.inputs[1])
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(both.outputs[0], mix.inputs[0])
    nt.links.new(g.outputs[0], mix.inputs[1])
    nt.links.new(tr.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    return m


def _wet_glass(bpy, name: str, wet, liquid_ior: float):
    """A glass whose inner wall (face attribute ``inner`` = 1) refracts at glass over liquid
    where the wet map (``froth.contact.WetMap``) says the liquid lies against it, and at glass
    over air elsewhere: the map is looked up by the azimuth around the glass's axis and the
    height of each shading point."""
    m, nt, out = _material(bpy, name)
    g = nt.nodes.new("ShaderNodeBsdfGlass")
    g.inputs["Roughness"].default_value = 0.0
    nt.links.new(g.outputs[0], out.inputs["Surface"])
    rows, cols = wet.image.shape
    img = bpy.data.images.new(name + "_wet", cols, rows, alpha=False, float_buffer=True)
    px = np.repeat(wet.image[..., None], 4, axis=-1)
    px[..., 3] = 1.0
    img.pixels.foreach_set(px.astype(np.float32).ravel())
    img.pack()
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    sub = nt.nodes.new("ShaderNodeVectorMath")
    sub.operation = "SUBTRACT"
    sub.inputs[1].default_value = (wet.centre[0], wet.centre[1], 0.0)
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(geo.outputs["Position"], sub.inputs[0])
    nt.links.new(sub.outputs["Vector"], sep.inputs[0])
    at2 = nt.nodes.new("ShaderNodeMath")
    at2.operation = "ARCTAN2"
    nt.links.new(sep.outputs["Y"], at2.inputs[0])
    nt.links.new(sep.outputs["X"], at2.inputs[1])
    u = nt.nodes.new("ShaderNodeMath")
    u.operation = "MULTIPLY_ADD"
    u.inputs[1].default_value = 1.0 / (2 * math.pi)
    u.inputs[2].default_value = 0.5
    nt.links.new(at2.outputs[0], u.inputs[0])
    v = nt.nodes.new("ShaderNodeMath")
    v.operation = "MULTIPLY_ADD"
    v.inputs[1].default_value = 1.0 / (wet.z1 - wet.z0)
    v.inputs[2].default_value = -wet.z0 / (wet.z1 - wet.z0)
    nt.links.new(sep.outputs["Z"], v.inputs[0])
    uv = nt.nodes.new("ShaderNodeCombineXYZ")
    nt.links.new(u.outputs[0], uv.inputs["X"])
    nt.links.new(v.outputs[0], uv.inputs["Y"])
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = img
    tex.interpolation = "Linear"
    tex.extension = "EXTEND"
    img.colorspace_settings.name = "Non-Color"
    nt.links.new(uv.outputs["Vector"], tex.inputs["Vector"])
    step = nt.nodes.new("ShaderNodeMath")
    step.operation = "GREATER_THAN"
    step.inputs[1].default_value = 0.5
    nt.links.new(tex.outputs["Color"], step.inputs[0])
    inner = nt.nodes.new("ShaderNodeAttribute")
    inner.attribute_type = "GEOMETRY"
    inner.attribute_name = "inner"
    w = nt.nodes.new("ShaderNodeMath")
    w.operation = "MULTIPLY"
    nt.links.new(step.outputs[0], w.inputs[0])
    nt.links.new(inner.outputs["Fac"], w.inputs[1])
    w2 = nt.nodes.new("ShaderNodeMath")
    w2.operation = "MULTIPLY"
    nt.links.new(w.outputs[0], w2.inputs[0])
    nt.links.new(_contact_switch(nt).outputs[0], w2.inputs[1])
    w = w2
    ior = nt.nodes.new("ShaderNodeMath")
    ior.operation = "MULTIPLY_ADD"
    ior.inputs[1].default_value = IOR_GLASS / liquid_ior - IOR_GLASS
    ior.inputs[2].default_value = IOR_GLASS
    nt.links.new(w.outputs[0], ior.inputs[0])
    nt.links.new(ior.outputs[0], g.inputs["IOR"])
    return m


def inner_faces(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """A glass's or tank's faces that face its inside: normals (by the winding, outward from the
    solid) towards the vertical axis through the middle of its bounds, or up above its foot."""
    v = np.asarray(v, float)
    t = np.asarray(t)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    ctr = (a + b + c) / 3
    lo, hi = v.min(0), v.max(0)
    rad = ctr[:, :2] - 0.5 * (lo[:2] + hi[:2])
    rn = np.linalg.norm(rad, axis=1)
    radial = np.einsum("ij,ij->i", n[:, :2], rad) / np.maximum(rn, 1e-12)
    return (radial < -0.5) | ((n[:, 2] > 0.7) & (ctr[:, 2] > lo[2] + 1e-6) & (ctr[:, 2] < hi[2] - 1e-6))


def _material(bpy, name: str):
    m = bpy.data.materials.new(name)
    nt = m.node_tree
    for node in list(nt.nodes):
        if node.type != "OUTPUT_MATERIAL":
            nt.nodes.remove(node)
    return m, nt, nt.nodes["Material Output"]


def _glass(bpy, name: str, ior: float, absorption=None):
    m, nt, out = _material(bpy, name)
    g = nt.nodes.new("ShaderNodeBsdfGlass")
    g.inputs["IOR"].default_value = ior
    g.inputs["Roughness"].default_value = 0.0
    nt.links.new(g.outputs[0], out.inputs["Surface"])
    if absorption is not None:
        a = np.asarray(absorption, float)
        dens = float(a.max())
        va = nt.nodes.new("ShaderNodeVolumeAbsorption")
        # Cycles: sigma_a = density (1 - colour) per channel.
        va.inputs["Color"].default_value = (*[float(1 - c / dens) for c in a], 1.0)
        va.inputs["Density"].default_value = dens
        nt.links.new(va.outputs[0], out.inputs["Volume"])
    return m


def _diffuse(bpy, name: str, color):
    m, nt, out = _material(bpy, name)
    d = nt.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (*map(float, color), 1.0)
    nt.links.new(d.outputs[0], out.inputs["Surface"])
    return m


def _foam(bpy, name: str, color, dry: bool):
    # A foam bubble's film: mostly diffuse (many scatterings), partly seen through, with the
    # film's faint reflection. Dry foam is whiter and more opaque than a wet bubble.
    m, nt, out = _material(bpy, name)
    d = nt.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (*map(float, color), 1.0)
    tr = nt.nodes.new("ShaderNodeBsdfTransparent")
    gl = nt.nodes.new("ShaderNodeBsdfGlossy")
    gl.inputs["Roughness"].default_value = 0.0
    fr = nt.nodes.new("ShaderNodeFresnel")
    fr.inputs["IOR"].default_value = 1.34
    film = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(fr.outputs[0], film.inputs[0])
    nt.links.new(tr.outputs[0], film.inputs[1])
    nt.links.new(gl.outputs[0], film.inputs[2])
    mix = nt.nodes.new("ShaderNodeMixShader")
    mix.inputs[0].default_value = 0.8 if dry else 0.45
    nt.links.new(film.outputs[0], mix.inputs[1])
    nt.links.new(d.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    return m


def _points(bpy, name: str, x: np.ndarray, r: np.ndarray, material, voxel: float | None = None):
    """Spheres at `x` of radii `r`: a vertex each, turned into Cycles points by geometry nodes;
    with `voxel`, their union instead, as a closed surface (Points to Volume at that voxel size,
    then Volume to Mesh), the boundary of a medium."""
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(x))
    me.vertices.foreach_set("co", np.asarray(x, np.float32).ravel())
    attr = me.attributes.new("radius", "FLOAT", "POINT")
    attr.data.foreach_set("value", np.asarray(r, np.float32))
    me.update()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    tree = bpy.data.node_groups.new(name + "_nodes", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    gi = tree.nodes.new("NodeGroupInput")
    go = tree.nodes.new("NodeGroupOutput")
    m2p = tree.nodes.new("GeometryNodeMeshToPoints")
    na = tree.nodes.new("GeometryNodeInputNamedAttribute")
    na.data_type = "FLOAT"
    na.inputs["Name"].default_value = "radius"
    sm = tree.nodes.new("GeometryNodeSetMaterial")
    sm.inputs["Material"].default_value = material
    tree.links.new(gi.outputs[0], m2p.inputs["Mesh"])
    tree.links.new(na.outputs["Attribute"], m2p.inputs["Radius"])
    geometry = m2p.outputs["Points"]
    if voxel is not None:
        p2v = tree.nodes.new("GeometryNodePointsToVolume")
        p2v.inputs["Density"].default_value = 1.0
        p2v.inputs["Resolution Mode"].default_value = "Size"
        p2v.inputs["Voxel Size"].default_value = float(voxel)
        tree.links.new(geometry, p2v.inputs["Points"])
        tree.links.new(na.outputs["Attribute"], p2v.inputs["Radius"])
        v2m = tree.nodes.new("GeometryNodeVolumeToMesh")
        v2m.inputs["Threshold"].default_value = 0.5
        tree.links.new(p2v.outputs["Volume"], v2m.inputs["Volume"])
        geometry = v2m.outputs["Mesh"]
    tree.links.new(geometry, sm.inputs["Geometry"])
    tree.links.new(sm.outputs["Geometry"], go.inputs[0])
    mod = ob.modifiers.new("points", "NODES")
    mod.node_group = tree
    return ob


# Light in a foam: the transport mean free path is proportional to the bubble diameter,
# about l* = 3.5 d (Durian, Weitz & Pine 1991, Science 252, 686: diffusing-wave spectroscopy
# of a shaving foam as it coarsens; it grows as the foam dries, Vera, Saint-Jalmes & Durian
# 2001, Appl. Opt. 40, 4210). Rendered as isotropic scattering with sigma_t = 1 / l*.
FOAM_LSTAR_PER_D = 3.5
# A foam's bubbles as the volume's spheres: grown by this factor so that packed spheres (the
# simulation keeps them just touching) fill the space between them, as the films and Plateau
# borders do. The largest hole of a dense packing of spheres of radius r, the octahedral one,
# lies sqrt(2) r from its neighbours' centres.
FOAM_FILL = 1.45
# Levels of the foam's local mean diameter, 15 % apart (``foam_levels``).
FOAM_LEVEL_STEP = 1.15


def foam_albedo(reflectance) -> np.ndarray:
    """The single-scattering albedo per channel that gives a deep, isotropically scattering
    medium the diffuse reflectance `reflectance` (the look's foam colour): Kubelka-Munk's
    R = (1 - s) / (1 + s) with s = sqrt(1 - albedo) (isotropic scattering)."""
    R = np.clip(np.asarray(reflectance, float), 1e-3, 0.999)
    s = (1 - R) / (1 + R)
    return 1 - s * s


def foam_levels(x: np.ndarray, r: np.ndarray, step: float = FOAM_LEVEL_STEP) -> list[tuple[float, np.ndarray]]:
    """The head's bubbles grouped by the foam's local mean diameter, for its scattering: light
    in a foam averages over its transport length l*, so the diameter that sets l* is the mean
    over a region of that size, not one bubble's. The head is cut into cubes of the l* of its
    mean diameter; each cube's mean diameter d is rounded to a level (levels `step` apart in
    ratio), and each bubble goes to its cube's level. Returns (level's diameter, bubble
    indices) per level, smallest first. Neighbouring levels meet only where the foam's mean size
    changes, so the media of two levels overlap only there."""
    if len(r) == 0:
        return []
    d = 2 * r
    cell = FOAM_LSTAR_PER_D * float(np.mean(d))
    key = np.floor((x - x.min(0)) / cell).astype(np.int64)
    _, cube = np.unique(key, axis=0, return_inverse=True)
    cube = cube.ravel()
    mean = np.bincount(cube, weights=d) / np.bincount(cube)
    level = np.round(np.log(mean / mean.min()) / math.log(step)).astype(np.int64)
    of = level[cube]
    out = []
    for v in np.unique(of):
        idx = np.nonzero(of == v)[0]
        out.append((float(np.mean(d[idx])), idx))
    return out


def head_boundary(x: np.ndarray, r: np.ndarray, others: np.ndarray | None = None) -> np.ndarray:
    """Which of the foam's bubbles (`x`, `r`) lie at its boundary: its top, its underside and
    against the glass, where a viewer sees single bubbles. A bubble is at the boundary when, in
    any of 14 directions (the axes and the cube's diagonals), the cell just beyond it holds no
    other foam bubble (nor one of `others`, the foam spheres outside the volume)."""
    if len(x) == 0:
        return np.zeros(0, bool)
    pts = x if others is None or len(others) == 0 else np.vstack([x, others])
    # Three median radii: a simulated head holds liquid between its bubbles, and a cell of 2.2
    # radii found holes inside it (70 % of the ale preview's head at 3 s marked boundary,
    # against 37 % within 2.5 radii of its top, underside or the glass; 3 radii: 34 %).
    cell = 3.0 * float(np.median(r))
    lo = pts.min(0) - 4 * cell
    key = lambda p: np.floor((p - lo) / cell).astype(np.int64)
    k = key(pts)
    dims = k.max(0) + 8
    occ = np.zeros(int(dims[0] * dims[1] * dims[2]), bool)
    flat = lambda k: (k[:, 0] * dims[1] + k[:, 1]) * dims[2] + k[:, 2]
    occ[flat(k)] = True
    dirs = [np.eye(3)[i] * s for i in range(3) for s in (-1, 1)]
    dirs += [np.array([a, b, c]) / math.sqrt(3) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
    edge = np.zeros(len(x), bool)
    for d in dirs:
        q = key(x + d[None, :] * (r[:, None] + cell))
        q = np.clip(q, 0, dims - 1)
        edge |= ~occ[flat(q)]
    return edge


def _foam_volume(bpy, name: str, x: np.ndarray, r: np.ndarray, look, voxel: float):
    """The head as a scattering medium, an object per level of the foam's local mean diameter
    (``foam_levels``): the union of its bubbles, grown by FOAM_FILL, made a closed surface by
    geometry nodes (Points to Volume, then Volume to Mesh), holding a homogeneous medium of
    sigma_t = 1 / l*(d) and the albedo of the look's foam colour (``foam_albedo``); the surface
    itself bends no ray. Cycles samples a homogeneous medium in a mesh in closed form: the same
    medium read from the grid (a density attribute) took 29 s a 320-px composite instead of
    3.1 s (docs/design/rendering.md, "The head as foam")."""
    albedo = foam_albedo(look.foam)
    obs = []
    for i, (d, idx) in enumerate(foam_levels(x, r)):
        sigma = 1.0 / (FOAM_LSTAR_PER_D * d)
        m, nt, out = _material(bpy, f"{name}{i}")
        sc = nt.nodes.new("ShaderNodeVolumeScatter")
        sc.inputs["Color"].default_value = (*map(float, albedo), 1.0)
        sc.inputs["Anisotropy"].default_value = 0.0
        ab = nt.nodes.new("ShaderNodeVolumeAbsorption")
        # Cycles: sigma_a = density (1 - colour).
        ab.inputs["Color"].default_value = (*map(float, albedo), 1.0)
        sc.inputs["Density"].default_value = sigma
        ab.inputs["Density"].default_value = sigma
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(sc.outputs[0], add.inputs[0])
        nt.links.new(ab.outputs[0], add.inputs[1])
        nt.links.new(add.outputs[0], out.inputs["Volume"])
        obs.append(_points(bpy, f"{name}{i}", x[idx], FOAM_FILL * r[idx], m, voxel))
    return obs


def _camera(bpy, cam: Camera):
    eye, tgt, up = (np.asarray(c, float) for c in (cam.position, cam.target, cam.up))
    z = eye - tgt
    z /= np.linalg.norm(z)
    xa = np.cross(up, z)
    xa /= np.linalg.norm(xa)
    ya = np.cross(z, xa)
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "HORIZONTAL"
    data.angle = math.radians(cam.fov)
    data.clip_start = 1e-3
    ob = bpy.data.objects.new("camera", data)
    from mathutils import Matrix

    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = xa, ya, z, eye
    ob.matrix_world = Matrix(m.tolist())
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.scene.camera = ob
    return ob


def _settings(bpy, size, spp: int, max_depth: int, seed: int, denoise: bool, accurate: bool):
    """The render settings and the world, made once a process; later frames only change them."""
    sc = bpy.context.scene
    if sc.world is None or sc.world.name != "studio":
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        world = bpy.data.worlds.new("studio")
        wn = world.node_tree
        env = wn.nodes.new("ShaderNodeTexEnvironment")
        env.image = _world_image(bpy)
        wn.links.new(env.outputs["Color"], wn.nodes["Background"].inputs["Color"])
        sc.world = world
        # The world's importance map at 256 x 128 instead of Cycles' automatic 1,024: the studio
        # is smooth, the map only guides where samples go (a 2-sample preview's error 0.0079
        # against 0.0078), and each frame's fresh render session builds it again (1.1 s at 1,024).
        world.cycles.sampling_method = "MANUAL"
        world.cycles.sample_map_resolution = 256
        sc.render.engine = "CYCLES"
        sc.render.image_settings.file_format = "PNG"
        sc.render.image_settings.color_mode = "RGBA"
        sc.render.image_settings.color_depth = "8"
        sc.view_settings.view_transform = "Standard"
        sc.view_settings.look = "None"
        sc.render.resolution_percentage = 100
        # The layers of a frame differ only in what is shown: keep the synced scene between them.
        sc.render.use_persistent_data = True
    cy = sc.cycles
    cy.device = "CPU"
    cy.samples = int(spp)
    cy.use_adaptive_sampling = False
    cy.seed = int(seed)
    cy.max_bounces = cy.transmission_bounces = cy.transparent_max_bounces = int(max_depth)
    cy.glossy_bounces = cy.diffuse_bounces = min(int(max_depth), 8)
    # The head is a deep scattering medium (optical depths of 3-10): its brightness stops
    # changing from 8 scatterings on (measured: 134.0 of 255 at 8, 16 and 32).
    cy.volume_bounces = 16
    cy.use_auto_tile = False
    # One light (the world): the light tree only costs time here (10 % measured).
    cy.use_light_tree = False
    cy.caustics_reflective = cy.caustics_refractive = True
    cy.use_denoising = bool(denoise)
    if denoise:
        cy.denoiser = "OPENIMAGEDENOISE"
        cy.denoising_input_passes = "RGB_ALBEDO_NORMAL"
        # ACCURATE denoises the albedo and normal passes before they guide the image: 2-7 %
        # less error for 0.6-0.7 s more a 320-px layer, 7 s more a 960-px composite, which a
        # final frame's 30 s cannot afford (docs/design/rendering.md); froth renders use FAST.
        cy.denoising_prefilter = "ACCURATE" if accurate else "FAST"
    sc.render.resolution_x, sc.render.resolution_y = int(size[0]), int(size[1])
    return sc


_RAYS = ("visible_camera", "visible_diffuse", "visible_glossy", "visible_transmission", "visible_volume_scatter", "visible_shadow")


def _show(ob, on: bool) -> None:
    """Shows or hides an object for every kind of ray. Unlike `hide_render`, this keeps it in the
    synced scene, so the next layer's render does not rebuild its geometry."""
    for attr in _RAYS:
        setattr(ob, attr, on)


def _clear(bpy) -> None:
    """Removes the previous frame's objects and the data they used (the world stays)."""
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.node_groups, bpy.data.cameras):
        for item in list(coll):
            coll.remove(item)
    for item in [im for im in bpy.data.images if im.name != "studio"]:
        bpy.data.images.remove(item)


def render_frame(frame: FrameData, look: Look, cam: Camera, paths: dict, size: tuple[int, int], spp: int,
                 max_depth: int, scratch: Path, seed: int = 0, denoise: bool = False, accurate: bool = False) -> None:
    """The layers of one frame (`paths`: layer -> PNG path) from one Blender scene: every object
    is built once and each layer renders the ones it shows. Each PNG (RGBA, sRGB) is written
    to a temporary name and renamed; `scratch` is a folder for Blender's own files."""
    bpy = _bpy()
    with _quiet():  # Cycles says on its first use that it found no CUDA library
        sc = _settings(bpy, size, spp, max_depth, seed, denoise, accurate)
        # Each frame starts a fresh render session (switching persistent data off frees it); the
        # frame's layers then share one. Kept across frames, it took a new frame's wet map for
        # the last frame's when the new image was allocated where the old one had been (it
        # knows an image by its address), and rendered 35-40 % of the ale preview's
        # composites with an earlier frame's contact line (tests/test_look.py).
        sc.render.use_persistent_data = False
        sc.render.use_persistent_data = True
    _clear(bpy)
    _camera(bpy, cam)
    groups: dict[str, list] = {"liquid": [], "bubbles": [], "foam": [], "glass": [], "floor": []}
    if frame.surface is not None:
        v, t, n = read_mesh_ply(frame.surface, normals=True)
        ob = _mesh(bpy, "liquid", v, t, n)
        ob.data.materials.append(_liquid(bpy, "liquid", look.ior, look.absorption))
        wall = frame.wall_faces if frame.wall_faces is not None and len(frame.wall_faces) == len(t) else np.zeros(len(t), bool)
        _face_attribute(ob, "wall", wall)
        groups["liquid"].append(ob)
    if len(frame.bubble_x):
        inside = frame.bubble_inside
        x, r = frame.bubble_x, frame.bubble_r
        if inside.any():
            if look.in_liquid == "gas":
                # Cycles takes a surface's index as inside over outside: gas over liquid, in the
                # composite and in the bubbles' own layer alike (as Mitsuba's layers draw them).
                # The liquid's absorption goes on through the small sphere.
                gas = _glass(bpy, "gas", IOR_GAS / look.ior)
            else:
                gas = _diffuse(bpy, "cream", look.foam)
            ob = _points(bpy, "gas", x[inside], r[inside], gas)
            groups["bubbles"].append(ob)
        # The head: its dry bubbles as a scattering medium, with single bubbles drawn only at
        # its boundary (top, underside, against the glass) and where the foam is still wet.
        head = ~inside & frame.bubble_dry
        wet = ~inside & ~frame.bubble_dry
        edge = np.zeros(len(x), bool)
        if head.any():
            edge[head] = head_boundary(x[head], r[head], x[wet])
            voxel = float(np.clip(0.6 * np.median(r[head]), 1.5e-4, 2e-3))
            groups["foam"] += _foam_volume(bpy, "head", x[head], r[head], look, voxel)
        for dry, sel in ((True, edge), (False, wet)):
            if sel.any():
                ob = _points(bpy, f"foam{int(dry)}", x[sel], r[sel], _foam(bpy, f"foam{int(dry)}", look.foam, dry))
                groups["foam"].append(ob)
    for k, (name, kind, p) in enumerate(frame.solids):
        v, t = read_mesh_ply(p)
        ob = _mesh(bpy, f"solid{k}", v, t, None, smooth=kind in ("glass", "container"))
        if kind in ("glass", "container") and k in frame.wet:
            ob.data.materials.append(_wet_glass(bpy, f"glass{k}", frame.wet[k], look.ior))
            _face_attribute(ob, "inner", inner_faces(v, t))
        elif kind in ("glass", "container"):
            ob.data.materials.append(_glass(bpy, f"glass{k}", IOR_GLASS))
        else:
            m, nt, out = _material(bpy, f"plastic{k}")
            pb = nt.nodes.new("ShaderNodeBsdfPrincipled")
            pb.inputs["Base Color"].default_value = (0.55, 0.56, 0.58, 1.0)
            pb.inputs["Roughness"].default_value = 0.3
            nt.links.new(pb.outputs[0], out.inputs["Surface"])
            ob.data.materials.append(m)
        groups["glass"].append(ob)
    if "composite" in paths:
        span = 40.0 * max(1e-3, float(np.linalg.norm(np.subtract(cam.position, cam.target))))
        cx, cy_ = float(cam.target[0]), float(cam.target[1])
        # A tenth of a millimetre below the glasses' feet: a floor in the plane of a foot would
        # hide it (two coincident surfaces).
        fz = frame.floor_z - 1e-4
        v = np.array([[cx - span, cy_ - span, fz], [cx + span, cy_ - span, fz], [cx + span, cy_ + span, fz], [cx - span, cy_ + span, fz]])
        ob = _mesh(bpy, "floor", v, np.array([[0, 1, 2], [0, 2, 3]]), None, smooth=False)
        ob.data.materials.append(_diffuse(bpy, "floor", (0.06, 0.06, 0.065)))
        groups["floor"].append(ob)
    for layer, path in paths.items():
        want = set(groups) if layer == "composite" else {layer}
        for g, obs in groups.items():
            for ob in obs:
                _show(ob, g in want)
        # Liquid and glass share their interface only where both are in the picture.
        _set_contact(bpy.data.materials, {"liquid", "glass"} <= want)
        # Layers: the world lights them but is not seen (a transparent background).
        sc.render.film_transparent = layer != "composite"
        render_still(bpy, Path(path), Path(scratch) / f"cycles_{layer}.png", size)


def render_still(bpy, path: Path, tmp: Path, size) -> None:
    """Renders the scene's current frame with Cycles to the PNG `path`. Blender writes its PNG to
    the scratch file `tmp`, and says "Saved" even when the disk or a file-size limit cut it
    short: the image is read back whole and written to its place by froth (`write_atomic`: a
    failure there is an error naming the file, and nothing half written is left)."""
    bpy.context.scene.render.filepath = str(tmp)
    with _quiet() as log:
        try:
            bpy.ops.render.render(write_still=True)
            err = None
        except RuntimeError as e:
            err = e
    if err is not None:
        raise RenderError(f"Cycles could not render {path}: {err} ({log.tail()})") from None
    data = _whole_png(tmp, size)
    tmp.unlink(missing_ok=True)
    if data is None:
        raise OSError(f"cannot write {path}: Cycles could not write its image whole (into {tmp.parent}: a full disk "
                      "or a file-size limit)")
    write_atomic(path, data)


def _whole_png(path: Path, size) -> bytes | None:
    """The bytes of a PNG that decodes whole to `size`, or None."""
    from PIL import Image

    try:
        data = path.read_bytes()
        with Image.open(io.BytesIO(data)) as im:
            im.load()
            return data if im.size == tuple(size) else None
    except (OSError, ValueError, SyntaxError):
        return None
