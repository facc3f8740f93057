"""The back layer (``--layers 2``, issue 11): which meshes bound a solid, what the back
pass stores, and what it does to the AO of both marches against Embree."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from robust_common import gpu

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.camera import Camera
from wgpu_psrao.gpu import get_context
from wgpu_psrao.reference_cli import reference_for_renderer
from wgpu_psrao.scene import Mesh, Scene
from wgpu_psrao.settings import Settings
from wgpu_psrao.solids import back_cull_mode, mesh_is_closed, triangle_solid_codes


# ------------------------------------------------------------- closed meshes
def test_closed_meshes_and_their_orientation():
    box = trimesh.creation.box()
    v, f = np.asarray(box.vertices), np.asarray(box.faces)
    assert mesh_is_closed(v, f) == 1
    assert mesh_is_closed(v, f[:, ::-1]) == -1  # wound inward
    assert mesh_is_closed(v, f[:-1]) == 0  # a hole
    assert mesh_is_closed(v, np.concatenate([f, f[:1]])) == 0  # an edge used three times
    soup = v[f].reshape(-1, 3)  # an STL-like soup: welded by equal positions
    assert mesh_is_closed(soup, np.arange(len(soup)).reshape(-1, 3)) == 1
    flat = np.zeros((4, 3))
    assert mesh_is_closed(flat, np.array([[0, 1, 2], [0, 2, 1], [1, 2, 3], [1, 3, 2]])) == 0
    plane = trimesh.creation.box().vertices[:4] * [1, 0, 1]
    assert mesh_is_closed(plane, np.array([[0, 1, 2], [1, 3, 2]])) == 0
    scene = load_scene()
    codes = triangle_solid_codes(scene.meshes)
    names = [m.name for m in scene.meshes]
    start = np.cumsum([0, *(m.triangle_count for m in scene.meshes)])
    floor = codes[start[names.index("floor")] : start[names.index("floor") + 1]]
    sphere = codes[start[names.index("sphere")] : start[names.index("sphere") + 1]]
    assert np.all(floor == 0) and np.all(sphere == 2 * (names.index("sphere") + 1))


# ------------------------------------------------------------- scenes
def ball_on_floor() -> Scene:
    """A ball 2 cm above a floor and a rotated box: the floor under them sees their
    undersides, which no front texel stores (issue 11's case)."""
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    box = trimesh.creation.box(extents=(0.6, 0.4, 0.5))
    box.apply_transform(trimesh.transformations.rotation_matrix(0.6, (0, 1, 0)))
    floor = trimesh.Trimesh(
        [[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], [[0, 2, 1], [0, 3, 2]]
    )
    meshes = [
        Mesh("floor", np.asarray(floor.vertices, float), np.asarray(floor.faces, np.uint32)),
        Mesh("ball", np.add(ball.vertices, (0.0, 0.52, 0.0)), np.asarray(ball.faces, np.uint32)),
        Mesh("box", np.add(box.vertices, (1.0, 0.25, 0.3)), np.asarray(box.faces, np.uint32)),
    ]
    cam = Camera((1.2, 1.4, 2.6), (0.4, 0.3, 0.0), (0.0, 1.0, 0.0), 50.0).validate()
    return Scene(cam, meshes, source="<ball on floor>")


def errors(scene, base, configs):
    r = Renderer(scene, base)
    r.render(outputs=("ao", "surface"))
    ref, mask = reference_for_renderer(r, base, rays=256, seed=1)
    out = {}
    for name, kw in configs.items():
        r.render(settings=base.replace(**kw), outputs=("ao", "surface"))
        e = r.ao().astype(np.float64)[mask] - ref.ao[mask]
        out[name] = (float(np.abs(e).mean()), float(e.mean()))
    return out


pytestmark = gpu


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_back_layer_sees_the_undersides_of_solids(march):
    base = Settings(width=96, height=72, samples=32, radius=0.6, storage="float", blur=False)
    err = errors(
        ball_on_floor(), base, {1: dict(march=march, layers=1), 2: dict(march=march, layers=2)}
    )
    (mae1, bias1), (mae2, bias2) = err[1], err[2]
    assert bias1 > 0.01, err  # one layer: too open under and beside the solids
    assert mae2 < 0.7 * mae1 and abs(bias2) < 0.5 * bias1, err


def test_thin_pole_keeps_its_accuracy_with_two_layers():
    # issue 11's target: the back layer brings no halo back (at most 0.002 worse)
    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=96, height=72, samples=32, storage="float", blur=False
    )
    cfg = {(m, n): dict(march=m, layers=n) for m in ("linear", "hierarchical") for n in (1, 2)}
    err = errors(scene, base, cfg)
    for m in ("linear", "hierarchical"):
        assert err[(m, 2)][0] <= err[(m, 1)][0] + 0.002, err


@pytest.mark.parametrize("size", [(96, 72), (128, 96)])
def test_hierarchical_march_enters_the_pole_past_its_silhouette_centre_lines(size):
    # the pole is two to three texels wide; a ray through its side texels beyond their
    # centre lines (outside the patch span) is still inside the solid. Tested only
    # within the span, the pole was too open at 96x72 (bias +0.0011) and, with its top
    # cap's back plane grazing to the wall, too dark at 128x96 (-0.0022, MAE 0.0089).
    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=size[0], height=size[1], samples=64, storage="float", blur=False, layers=2
    )
    err = errors(scene, base, {m: dict(march=m) for m in ("linear", "hierarchical")})
    (mae_h, bias_h), (mae_l, _) = err["hierarchical"], err["linear"]
    assert abs(bias_h) <= 0.0008 and mae_h <= mae_l, err


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_open_meshes_have_no_back_layer_and_keep_their_ao(march):
    import test_march

    scene = test_march.bowl(3)  # an open hemisphere: no solid anywhere
    # one direction set for both layer counts (auto gives the thesis' one-layer linear
    # march R2, the layered one the lattice)
    s = Settings(width=64, height=48, samples=8, radius=1.5, storage="packed", march=march)
    s = s.replace(directions="lattice")
    r = Renderer(scene, s)
    r.render(settings=s, outputs=("ao",))
    one = r.ao()
    r.render(settings=s.replace(layers=2, back_pass="raster"), outputs=("ao",))
    assert "back_depth" in r.res
    assert np.array_equal(r.ao(), one)
    assert np.all(r.read_texture("back_position")[..., 3] == 0.0)


@pytest.mark.parametrize("back_pass", ["raster", "compute", "fused"])
def test_back_layer_lies_behind_the_front_on_the_same_solid(back_pass):
    scene = load_scene()
    s = scene.render_settings().replace(
        width=80, height=60, samples=2, storage="triangle-id", layers=2, back_pass=back_pass
    )
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    front = r.read_texture("normal")
    back = r.read_texture("back_normal")
    back_pos = r.read_texture("back_position")
    has = back_pos[..., 3] > 0.5
    assert has.sum() > 0.1 * has.size  # the sphere, box, torus, wall, steps
    assert np.all(back[..., 3][has] > front[..., 3][has])  # deeper along the view axis
    # the back triangle belongs to the front triangle's closed mesh
    codes = triangle_solid_codes(scene.meshes)
    fid = r.read_texture("tri_id").astype(np.int64) - 1
    bid = r.read_texture("back_tri_id").astype(np.int64) - 1
    assert np.all(bid[~has & (bid >= 0)] >= 0)
    ok = has & (fid >= 0) & (bid >= 0)
    assert np.array_equal(codes[fid[ok]] >> 1, codes[bid[ok]] >> 1)
    assert np.all(codes[fid[ok]] > 0)
    # where the front is the (open) floor there is no back layer
    assert not np.any(has & (codes[np.maximum(fid, 0)] == 0))


def test_back_pass_culls_only_faces_it_would_discard():
    codes = np.array([0, 4, 4, 6], np.uint32)  # an open mesh, two closed ones wound outward
    assert back_cull_mode(codes) == "front"
    assert back_cull_mode(codes | np.array([0, 1, 1, 1], np.uint32)) == "back"  # all inward
    assert back_cull_mode(codes | np.array([0, 0, 0, 1], np.uint32)) == "none"  # both
    assert back_cull_mode(np.zeros(3, np.uint32)) is None  # no solid: nothing to draw


@pytest.mark.parametrize("flip", [(), ("ball", "box"), ("ball",)])
def test_culled_back_pass_stores_what_the_unculled_one_does(flip, monkeypatch):
    # the raster's culling drops exactly the fragments back_candidate would discard,
    # for closed meshes wound outward, inward, and both in one scene
    import wgpu_psrao.solids as solids

    scene = ball_on_floor()
    for m in scene.meshes:
        if m.name in flip:
            m.indices = np.ascontiguousarray(m.indices[:, ::-1])
    codes = triangle_solid_codes(scene.meshes)
    assert back_cull_mode(codes) == {0: "front", 2: "back", 1: "none"}[len(flip)]
    s = Settings(width=80, height=60, samples=2, storage="triangle-id", layers=2)
    s = s.replace(back_pass="raster")  # the culling is the raster pass's
    out = []
    for cull in (solids.back_cull_mode, lambda codes: "none"):
        monkeypatch.setattr(solids, "back_cull_mode", cull)
        r = Renderer(scene, s)
        r.render(outputs=("ao",))
        out.append((r.read_texture("back_tri_id"), r.ao()))
    assert (out[0][0] > 0).sum() > 500  # the ball's and the box's back faces
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_the_frame_holds_the_back_layer_only_where_two_layers_are_read():
    scene = load_scene()
    s = scene.render_settings().replace(width=40, height=30, samples=2, storage="packed")
    r = Renderer(scene, s)
    layer = {"back_tri_packed", "back_position", "back_normal"}
    # 7,696 triangles on 1,850 render pixels: with 64-bit atomics the auto back pass
    # is the fused one: no back pass, no big-triangle list (the raster walked them)
    f = r.render(settings=s.replace(layers=2), outputs=("ao",))
    if r.ctx.has_atomic64:
        assert f.plan.back_pass == "fused" and f.passes[:3] == ["triangle", "surface", "ao"]
        assert layer | {"back_key"} <= set(r.res.items) and "back_big" not in r.res
    f = r.render(settings=s.replace(layers=2, back_pass="compute"), outputs=("ao",))
    # the compute back pass writes the back planes itself: no back surface pass
    assert f.passes[:4] == ["triangle", "surface", "back", "ao"]
    words = {"back_key"} if r.ctx.has_atomic64 else {"back_depth_bits", "back_winner"}
    assert layer | words | {"back_big"} <= set(r.res.items)
    assert "back_depth" not in r.res
    f = r.render(settings=s.replace(layers=2, back_pass="raster"), outputs=("ao",))
    assert f.passes[:2] == ["back", "back_surface"]  # the front passes did not change
    assert layer | {"back_depth"} <= set(r.res.items)
    assert not {"back_key", "back_depth_bits", "back_winner", "back_big"} & set(r.res.items)
    f = r.render(settings=s.replace(layers=2, method="gtao"), outputs=("ao",))
    assert "back" not in f.passes and "back_tri_packed" not in r.res
    # vbao reads the back layer (its samples' thickness): the back pass runs again
    f = r.render(settings=s.replace(layers=2, method="vbao", back_pass="compute"), outputs=("ao",))
    assert f.passes[:2] == ["back", "ao"] and layer <= set(r.res.items)
    r.render(settings=s.replace(layers=2, view="back_depth"), outputs=("image",))
    img = r.image()
    assert img[..., 0].std() > 5  # depth shading, not one colour
    from wgpu_psrao.errors import InputError

    with pytest.raises(InputError, match="view 'back_depth'"):
        r.render(settings=s.replace(view="back_depth"), outputs=("image",))


# ------------------------------------------------------ the compute back pass
def back_layers(scene, s, passes=("raster", "compute")):
    """Per back pass (raster, compute, fused): its stored textures by name, the
    triangle ids (0: none) and the AO."""
    from wgpu_psrao.frame import BACK
    from wgpu_psrao.passes.triangle import TARGETS

    r = Renderer(scene, s)
    out = []
    for bp in passes:
        f = r.render(settings=s.replace(back_pass=bp), outputs=("ao",))
        # the fused back layer is the triangle and surface passes' work: no back pass
        assert ("back" in f.passes) == (bp != "fused") and f.plan.back_pass == bp
        assert ("back_depth" in r.res) == (bp == "raster")  # compute: no depth attachment
        assert ("back_surface" in f.passes) == (bp == "raster")
        names = [BACK + n for n, _ in TARGETS[s.storage]] + ["back_position", "back_normal"]
        tex = {n.removeprefix(BACK): r.read_texture(n) for n in names}
        ids = tex["tri_packed"][..., 3] if s.storage == "packed" else tex["tri_id"]
        out.append((tex, ids.astype(np.int64), r.ao()))
    return out


@pytest.mark.parametrize("storage", ["packed", "float", "triangle-id"])
@pytest.mark.parametrize("scene_name", ["default", "ball"])
def test_compute_back_pass_finds_the_raster_back_layer(storage, scene_name):
    # the same pixels covered, the same triangle at nearly every one (the others: a
    # pixel centre on an edge two candidates share), there word for word the same
    # storage and bit for bit the same plane (the compute pass's resolve writes it)
    # and so does the fused pass, whose candidates the front pass's fragment stage kept
    scene = ball_on_floor() if scene_name == "ball" else load_scene()
    s = Settings(width=80, height=60, samples=4, storage=storage, layers=2)
    passes = ("raster", "compute", "fused") if get_context().has_atomic64 else ("raster", "compute")
    (tex_r, id_r, ao_r), *others = back_layers(scene, s, passes)
    covered = id_r > 0
    assert covered.sum() > 300
    for tex_c, id_c, ao_c in others:
        assert np.array_equal(covered, id_c > 0)
        same = id_r == id_c
        assert same[covered].mean() >= 0.99
        for name in tex_r:
            assert np.array_equal(tex_r[name][same], tex_c[name][same]), name
        assert np.abs(ao_r - ao_c).mean() < 1e-3


def test_compute_back_pass_clips_at_the_near_plane():
    # a beam running past the camera: its far faces reach behind the eye, so the compute
    # pass clips them at the near plane (one or two triangles each), as the raster does
    beam = trimesh.creation.box(extents=(0.5, 0.5, 12.0))
    floor = trimesh.Trimesh(
        [[-6, -1, -9], [6, -1, -9], [6, -1, 9], [-6, -1, 9]], [[0, 2, 1], [0, 3, 2]]
    )
    meshes = [
        Mesh("floor", np.asarray(floor.vertices, float), np.asarray(floor.faces, np.uint32)),
        Mesh("beam", np.add(beam.vertices, (0.7, -0.6, 0.0)), np.asarray(beam.faces, np.uint32)),
    ]
    cam = Camera((0.0, 0.0, 0.0), (0.0, -0.3, -1.0), (0.0, 1.0, 0.0), 60.0).validate()
    scene = Scene(cam, meshes, source="<beam past the eye>")
    s = Settings(width=80, height=60, samples=4, storage="triangle-id", layers=2, guard_band=0)
    r = Renderer(scene, s)
    near, _ = r.clip_planes()
    v = meshes[1].positions @ np.asarray(cam.basis()[2])  # along the view axis
    assert v.min() < near < v.max()  # the beam does cross the near plane
    (_, id_r, ao_r), (_, id_c, ao_c) = back_layers(scene, s)
    covered = id_r > 0
    assert covered.sum() > 200
    assert (covered != (id_c > 0)).sum() <= 0.01 * covered.sum()
    assert (id_r == id_c)[covered].mean() >= 0.99
    assert np.abs(ao_r - ao_c).mean() < 1e-3


def test_compute_back_pass_dispatches_rows_past_the_group_limit(monkeypatch):
    # more than MAX_GROUPS workgroups of triangles take rows: the same layer
    import wgpu_psrao.passes.triangle as tri

    scene = ball_on_floor()
    s = Settings(width=64, height=48, samples=2, storage="packed", layers=2, back_pass="compute")
    r = Renderer(scene, s)
    r.render(outputs=("ao",))
    one_row = r.read_texture("back_tri_packed")
    assert (r.triangle_count + 63) // 64 > 3
    monkeypatch.setattr(tri, "MAX_GROUPS", 3)
    r.invalidate()
    r.render(outputs=("ao",))
    assert np.array_equal(r.read_texture("back_tri_packed"), one_row)
    assert (one_row[..., 3] > 0).sum() > 200


def test_compute_back_pass_of_open_meshes_is_empty():
    import test_march

    scene = test_march.bowl(3)  # no solid anywhere
    s = Settings(width=64, height=48, samples=8, radius=1.5, storage="packed")
    s = s.replace(directions="lattice")  # the same set at both layer counts
    r = Renderer(scene, s)
    r.render(settings=s, outputs=("ao",))
    one = r.ao()
    r.render(settings=s.replace(layers=2, back_pass="compute"), outputs=("ao",))
    assert np.array_equal(r.ao(), one)
    assert np.all(r.read_texture("back_tri_packed") == 0)
    assert np.all(r.read_texture("back_position")[..., 3] == 0.0)


def test_auto_back_pass_follows_the_triangle_density():
    from wgpu_psrao.frame import back_pass_for

    s = Settings(width=100, height=50, guard_band=5)  # 110 x 60 render pixels
    assert back_pass_for(s, 6600) == "compute"  # two phases: from one per pixel
    assert back_pass_for(s, 6599) == "raster"
    assert back_pass_for(s, 6599, guard=0) == "compute"  # an auto band resolved to 0
    assert back_pass_for(s, 1, atomic64=True) == "compute"  # one phase: always
    assert back_pass_for(s, 0, atomic64=True) == "compute"
    assert back_pass_for(s, 6599, atomic64=True) == "compute"
    assert back_pass_for(s, 6600, atomic64=True) == "fused"  # from one per pixel
    assert back_pass_for(s.replace(back_pass="compute"), 1) == "compute"
    assert back_pass_for(s.replace(back_pass="raster"), 10**6) == "raster"
    assert back_pass_for(s.replace(back_pass="fused"), 1, atomic64=True) == "fused"
    assert back_pass_for(s.replace(back_pass="fused"), 10**6) == "compute"  # 64-bit words
    # the renderer resolves it with the scene's triangle count and its device: here
    # one without 64-bit atomics, where the density decides
    from wgpu_psrao.gpu import create_context

    scene = ball_on_floor()  # 1,294 triangles
    ctx = create_context(without_features=("shader-int64-atomic-all-ops",))
    assert not ctx.has_atomic64
    r = Renderer(scene, Settings(width=16, height=12, layers=2, guard_band=0), context=ctx)
    assert r.triangle_count >= 16 * 12 and r.plan(outputs=("ao",)).back_pass == "compute"
    assert r.plan(r.settings.replace(width=400, height=400), ("ao",)).back_pass == "raster"
    # and meta.json says which ran
    from wgpu_psrao.export import metadata

    for settings, ran in (
        (r.settings, "compute"),
        (r.settings.replace(width=400, height=400), "raster"),
        (r.settings.replace(layers=1), None),
    ):
        frame = r.render(settings=settings, outputs=("ao",))
        assert metadata(r, frame, settings)["back_pass"] == ran


def test_compute_back_pass_is_the_same_with_and_without_64_bit_atomics():
    # one 64-bit atomicMax of (depth, complement of the index) against two 32-bit phases
    from wgpu_psrao.gpu import create_context, get_context

    if not get_context().has_atomic64:
        pytest.skip("this adapter has no 64-bit atomics: only the two-phase path runs")
    scene = ball_on_floor()
    s = Settings(width=80, height=60, samples=4, storage="packed", layers=2, back_pass="compute")
    out = []
    for ctx in (get_context(), create_context(without_features=("shader-int64-atomic-all-ops",))):
        r = Renderer(scene, s, context=ctx)
        assert r.plan(outputs=("ao",)).atomic64 == ctx.has_atomic64
        r.render(outputs=("ao",))
        held = {"back_key"} if ctx.has_atomic64 else {"back_depth_bits", "back_winner"}
        assert held <= set(r.res.items)
        out.append((r.read_texture("back_tri_packed"), r.ao()))
    assert (out[0][0][..., 3] > 0).sum() > 300
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def ball_render(
    back_pass, scale=1.0, shift=(0.0, 0.0, 0.0), storage="float", march="linear", layers=2
):
    """ball_on_floor with two layers (or three), scaled and shifted: (AO, mask, back
    triangle ids, with three layers the peel layer's after them)."""
    base = ball_on_floor()
    sh = np.asarray(shift)
    meshes = [Mesh(m.name, m.positions * scale + sh, m.indices) for m in base.meshes]
    c = base.camera
    cam = Camera(
        tuple(np.asarray(c.eye) * scale + sh),
        tuple(np.asarray(c.target) * scale + sh),
        c.up,
        c.fov_y,
    ).validate()
    s = Settings(
        width=64,
        height=48,
        samples=32,
        steps=32,
        radius=0.6 * scale,
        blur=False,
        storage=storage,
        march=march,
        layers=layers,
        back_pass=back_pass,
        guard_band=0,
    )
    r = Renderer(Scene(cam, meshes, source="<ball on floor>"), s)
    r.render(outputs=("ao", "surface"))
    ids = r.read_texture("back_tri_id")
    if layers == 3:
        ids = np.stack([ids, r.read_texture("peel_tri_id")])
    return r.ao().astype(np.float64), r.surface()[0], ids


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
@pytest.mark.parametrize("back_pass", ["raster", "compute", "fused"])
def test_two_layers_keep_the_scale_and_far_offset_invariances(back_pass, march):
    # the robustness suite's invariances (test_robust_e2e.py) with a solid's back layer:
    # a power-of-two scale changes no float operation's result, so nothing moves; far
    # from the origin the camera-relative positions keep the layer and the AO
    from test_robust_e2e import ao_difference

    a, m, ids = ball_render(back_pass, march=march)
    assert (ids > 0).sum() > 300
    b, m2, ids2 = ball_render(back_pass, scale=1024.0, march=march)
    assert np.array_equal(m, m2) and np.array_equal(ids, ids2) and np.array_equal(a, b)
    for shift in ((1e4, -3e3, 5e4), (123456.789, 0.0, -98765.4321)):
        b, m2, ids2 = ball_render(back_pass, shift=shift, march=march)
        mm = m & m2
        assert (m == m2).mean() > 0.99, shift
        assert ((ids > 0) == (ids2 > 0)).mean() > 0.99, shift
        diff, allowed = ao_difference(a, b, mm)
        assert diff <= allowed, (shift, diff, allowed)


# ------------------------------------------------------ the fused back pass
def needs_atomic64():
    if not get_context().has_atomic64:
        pytest.skip("this adapter has no 64-bit atomics: --back-pass fused runs as compute")


def fused_layers(scene, s, passes=("compute", "fused")):
    """Per back pass: (front ids, back ids, back positions) of ``scene``."""
    out = []
    for bp in passes:
        r = Renderer(scene, s.replace(back_pass=bp))
        f = r.render(outputs=("ao", "surface"))
        assert f.plan.back_pass == bp
        ids = (r.read_texture(n).astype(np.int64) for n in ("tri_id", "back_tri_id"))
        out.append((*ids, r.read_texture("back_position").astype(np.float64)))
    return out


def test_fused_front_pass_stores_the_front_layer_of_the_plain_one():
    # the fragment stage's atomics change what it does, not what it writes
    needs_atomic64()
    s = Settings(width=80, height=60, samples=2, storage="triangle-id", layers=2)
    (front_c, back_c, _), (front_f, back_f, _) = fused_layers(load_scene(), s)
    assert np.array_equal(front_c, front_f)
    assert (back_f > 0).sum() > 300 and np.array_equal(back_c > 0, back_f > 0)


def overlapping_boxes() -> Scene:
    """Two closed boxes, the second pushed halfway into the first, over a floor."""
    a = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    b = trimesh.creation.box(extents=(0.6, 0.6, 1.6))
    floor = trimesh.Trimesh(
        [[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], [[0, 2, 1], [0, 3, 2]]
    )
    meshes = [
        Mesh("floor", np.asarray(floor.vertices, float), np.asarray(floor.faces, np.uint32)),
        Mesh("a", np.add(a.vertices, (0.0, 0.5, 0.0)), np.asarray(a.faces, np.uint32)),
        Mesh("b", np.add(b.vertices, (0.3, 0.5, 0.6)), np.asarray(b.faces, np.uint32)),
    ]
    cam = Camera((1.8, 1.6, 2.8), (0.0, 0.4, 0.0), (0.0, 1.0, 0.0), 45.0).validate()
    return Scene(cam, meshes, source="<overlapping boxes>")


def test_fused_back_layer_of_intersecting_meshes_is_the_nearer_exit():
    # where another closed mesh's back face comes before the front mesh's exit, the
    # fused pass keeps it: a thinner solid, inside the front mesh, never a thicker one
    needs_atomic64()
    scene = overlapping_boxes()
    s = Settings(width=96, height=72, samples=2, storage="triangle-id", layers=2, guard_band=0)
    (front, back_c, pos_c), (_, back_f, pos_f) = fused_layers(scene, s)
    has = back_c > 0
    assert has.sum() > 500 and np.array_equal(has, back_f > 0)
    codes = triangle_solid_codes(scene.meshes) >> 1
    differ = has & (back_c != back_f)
    assert differ.sum() > 50  # the overlap
    # the compute pass keeps the front mesh's exit, the fused one the other box's
    assert np.all(codes[back_c[differ] - 1] == codes[front[differ] - 1])
    assert np.all(codes[back_f[differ] - 1] != codes[front[differ] - 1])
    dist_c = np.linalg.norm(pos_c[..., :3], axis=-1)
    dist_f = np.linalg.norm(pos_f[..., :3], axis=-1)
    assert np.all(dist_f[differ] < dist_c[differ])  # nearer: a sub-interval
    assert np.array_equal(dist_f[has & ~differ], dist_c[has & ~differ])


def test_fused_back_layer_is_empty_where_the_eye_is_inside_a_solid():
    # inside a closed room the front layer is the room's back faces: the nearest back
    # face at those pixels is the front triangle itself, so no interval; a ball in the
    # room keeps its own
    needs_atomic64()
    room = trimesh.creation.box(extents=(6.0, 4.0, 6.0))
    ball = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    meshes = [
        Mesh("room", np.add(room.vertices, (0.0, 2.0, 0.0)), np.asarray(room.faces, np.uint32)),
        Mesh("ball", np.add(ball.vertices, (0.0, 0.5, 0.0)), np.asarray(ball.faces, np.uint32)),
    ]
    cam = Camera((0.0, 1.5, 2.5), (0.0, 0.5, 0.0), (0.0, 1.0, 0.0), 60.0).validate()
    scene = Scene(cam, meshes, source="<ball in a room>")
    s = Settings(width=80, height=60, samples=2, storage="triangle-id", layers=2, guard_band=0)
    (_, back_c, _), (front, back_f, _) = fused_layers(scene, s)
    room_px = (front > 0) & (front <= len(room.faces))
    assert room_px.sum() > 0.5 * front.size
    # (the compute pass once kept the front triangle itself at half of them: its own
    # interpolated depth of it rounded below the raster's)
    assert np.all(back_f[room_px] == 0) and np.all(back_c[room_px] == 0)
    ball_px = front > len(room.faces)
    assert ball_px.sum() > 200 and np.all(back_f[ball_px] > len(room.faces))


def test_fused_back_pass_runs_with_the_front_pass_that_kept_it():
    # layers 1 -> 2 re-runs the front pass (it now keeps the candidates); the layer
    # survives a peel pass that reused the per-pixel word: it is a fresh frame's
    needs_atomic64()
    scene = ball_on_floor()
    s = Settings(width=64, height=48, samples=2, storage="packed", back_pass="fused")
    fresh = Renderer(scene, s.replace(layers=2))
    fresh.render(outputs=("ao",))
    want = fresh.read_texture("back_tri_packed")
    assert (want[..., 3] > 0).sum() > 200
    r = Renderer(scene, s)
    r.render(outputs=("ao",))
    f = r.render(settings=s.replace(layers=2), outputs=("ao",))
    assert "triangle" in f.passes
    assert np.array_equal(r.read_texture("back_tri_packed"), want)
    f = r.render(settings=s.replace(layers=3), outputs=("ao",))
    assert "peel" in f.passes
    f = r.render(settings=s.replace(layers=2), outputs=("ao",))
    assert np.array_equal(r.read_texture("back_tri_packed"), want)
    # a re-run surface pass (here: its stage invalidated, as the bench does) brings the
    # front pass along, since the peel pass reused the word
    r.invalidate("surface")
    f = r.render(settings=s.replace(layers=3), outputs=("ao",))
    assert f.passes[:2] == ["triangle", "surface"]
    assert np.array_equal(r.read_texture("back_tri_packed"), want)


# ------------------------------------------------------ vbao with the back layer
def test_vbao_with_the_back_layer_sees_the_solids_thickness():
    # vbao's constant thickness lets light through behind a solid thicker than it:
    # the floor under the ball is too open. With --layers 2 a sample's interval
    # reaches the back face behind it (vbao_pass.wgsl, vb_layer_back).
    base = Settings(
        width=96, height=72, samples=16, steps=16, radius=0.6, storage="triangle-id", blur=False
    )
    base = base.replace(method="vbao")
    err = errors(ball_on_floor(), base, {1: dict(layers=1), 2: dict(layers=2)})
    (mae1, bias1), (mae2, bias2) = err[1], err[2]
    # measured (96x72, 16 x 16, thickness 0.15, Embree 256 rays): MAE 0.0215 -> 0.0115,
    # bias +0.0199 -> +0.0091 (psrao, two layers, float, 32 x 16: 0.0094, -0.0003)
    assert bias1 > 0.01, err  # one layer: too open under and beside the solids
    assert mae2 < 0.8 * mae1 and bias2 < 0.6 * bias1, err


def test_vbao_with_the_back_layer_keeps_the_thin_pole_open_and_its_ao_finite():
    # the pole is thinner than the thickness, which stays vbao's floor: no halo
    # comes back (64x48, 16 x 16: MAE 0.0079 with either), and no sample's back
    # plane (grazing ones included) makes a NaN
    scene = load_scene(scene_path("thin"))
    base = scene.render_settings().replace(
        width=64, height=48, samples=16, steps=16, storage="triangle-id", blur=False
    )
    base = base.replace(method="vbao")
    err = errors(scene, base, {1: dict(layers=1), 2: dict(layers=2)})
    assert abs(err[2][0] - err[1][0]) <= 0.002 and abs(err[2][1]) < 0.01, err
    for name in ("default", "thin", "bunny"):
        if name == "bunny" and not scene_path(name).exists():
            continue
        sc = load_scene(scene_path(name))
        s = sc.render_settings().replace(
            width=48, height=36, method="vbao", layers=2, samples=4, steps=8, blur=False
        )
        r = Renderer(sc, s)
        f = r.render(outputs=("ao", "surface"))
        assert f.plan.back and "back_position" in r.res.items
        ao = r.ao()
        assert np.all(np.isfinite(ao)) and ao.min() >= 0.0 and ao.max() <= 1.0, name
