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


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_open_meshes_have_no_back_layer_and_keep_their_ao(march):
    import test_march

    scene = test_march.bowl(3)  # an open hemisphere: no solid anywhere
    s = Settings(width=64, height=48, samples=8, radius=1.5, storage="packed", march=march)
    r = Renderer(scene, s)
    r.render(settings=s, outputs=("ao",))
    one = r.ao()
    r.render(settings=s.replace(layers=2), outputs=("ao",))
    assert "back_depth" in r.res
    assert np.array_equal(r.ao(), one)
    assert np.all(r.read_texture("back_position")[..., 3] == 0.0)


def test_back_layer_lies_behind_the_front_on_the_same_solid():
    scene = load_scene()
    s = scene.render_settings().replace(
        width=80, height=60, samples=2, storage="triangle-id", layers=2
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
    out = []
    for cull in (solids.back_cull_mode, lambda codes: "none"):
        monkeypatch.setattr(solids, "back_cull_mode", cull)
        r = Renderer(scene, s)
        r.render(outputs=("ao",))
        out.append((r.read_texture("back_tri_id"), r.ao()))
    assert (out[0][0] > 0).sum() > 500  # the ball's and the box's back faces
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_the_frame_holds_the_back_layer_only_for_psrao_with_two_layers():
    scene = load_scene()
    s = scene.render_settings().replace(width=40, height=30, samples=2, storage="packed")
    r = Renderer(scene, s)
    f = r.render(settings=s.replace(layers=2), outputs=("ao",))
    assert f.passes[:4] == ["triangle", "surface", "back", "back_surface"]
    assert {"back_depth", "back_tri_packed", "back_position", "back_normal"} <= set(r.res.items)
    f = r.render(settings=s.replace(layers=2, method="gtao"), outputs=("ao",))
    assert "back" not in f.passes and "back_tri_packed" not in r.res
    r.render(settings=s.replace(layers=2, view="back_depth"), outputs=("image",))
    img = r.image()
    assert img[..., 0].std() > 5  # depth shading, not one colour
    from wgpu_psrao.errors import InputError

    with pytest.raises(InputError, match="view 'back_depth'"):
        r.render(settings=s.replace(view="back_depth"), outputs=("image",))
