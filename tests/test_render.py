"""End-to-end renders on the GPU (lavapipe in CI) with assertions that can fail."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wgpu_psrao import Camera, Renderer, Scene, Settings, load_scene
from wgpu_psrao.oracles import (
    plane_triangles,
    v_groove_occlusion,
    v_groove_occlusion_finite,
    v_groove_triangles,
)
from wgpu_psrao.packing import pack_triangles, quantization_step
from wgpu_psrao.scene import Mesh

pytestmark = pytest.mark.gpu
MODES = ("packed", "float", "triangle-id")


def _render(scene, **kw):
    r = Renderer(scene, Settings(**{"width": 96, "height": 72, "blur": False, **kw}))
    frame = r.render(outputs=("image", "ao", "surface"))
    return r, frame


@pytest.mark.parametrize("storage", MODES)
def test_open_plane_is_unoccluded(storage):
    cam = Camera((0.3, 2.0, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 50.0)
    scene = Scene.from_triangles(plane_triangles(40.0, divisions=8), cam)
    r, _ = _render(scene, storage=storage, samples=32, steps=32, radius=2.0)
    mask, _, normal = r.surface()
    ao = r.ao()
    assert mask.mean() > 0.5
    # No self-intersection anywhere: not one direction of one pixel is occluded.
    assert np.all(ao[mask] == 1.0), f"{(ao[mask] < 1).sum()} pixels see their own plane"
    assert np.allclose(normal[mask], [0.0, 1.0, 0.0], atol=1e-5)


@pytest.mark.parametrize("alpha_deg", [60, 90, 120])
@pytest.mark.parametrize("storage", MODES)
def test_v_groove_matches_oracle(alpha_deg, storage):
    """Viewed along its bisector, every face pixel of a V-groove shares one oracle.

    Finite faces and radius make the true occlusion of a point at slant distance s
    from the crease a little smaller than (1 + cos a) / 2; that exact value for the
    rendered geometry comes from deterministic quadrature, and the quadrature in
    turn is checked against the closed form.
    """
    a = math.radians(alpha_deg)
    depth, length, radius = 1.6, 4.0, 1.5
    top = depth
    cam = Camera((0.0, top + 8.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 32.0)
    scene = Scene.from_triangles(v_groove_triangles(a, length, depth, divisions=2), cam)
    samples = 64
    r, _ = _render(
        scene, storage=storage, samples=samples, steps=32, radius=radius, width=128, height=128
    )
    mask, pos, _ = r.surface()
    ao = r.ao()
    s = np.hypot(pos[..., 0], pos[..., 1])
    sel = mask & (s < 0.12) & (np.abs(pos[..., 2]) < 0.3) & (pos[..., 0] < 0)
    assert sel.sum() >= 10
    truth = v_groove_occlusion_finite(a, s[sel], pos[..., 2][sel], radius, length, depth, grid=512)
    occlusion = 1.0 - ao[sel]
    p = float(truth.mean())
    # binary visibility: sigma of the mean over all directions of all pixels
    sigma = math.sqrt(p * (1 - p) / (samples * sel.sum()))
    quad_err = 2.0 / 512
    assert abs(occlusion.mean() - p) <= 5 * sigma + quad_err, (occlusion.mean(), p, sigma)
    # and the geometry is close to the infinite oracle (bias of order s / R, documented)
    assert abs(p - v_groove_occlusion(a)) < 0.04


def test_quadrature_oracle_tends_to_closed_form():
    for alpha in (math.radians(60), math.radians(90), math.radians(120)):
        far = v_groove_occlusion_finite(alpha, 1.0, 0.0, 1e7, 1e7, 1e7, grid=512)
        assert abs(float(far) - v_groove_occlusion(alpha)) < 2.0 / 512


def test_storage_modes_agree():
    scene = load_scene()
    settings = dict(samples=16, steps=16, radius=0.6, width=96, height=72)
    results = {}
    for storage in MODES:
        r, _ = _render(scene, storage=storage, **settings)
        results[storage] = (r.ao(), *r.surface(), r)
    ao_f, mask_f, pos_f, nrm_f, _ = results["float"]
    ao_t, mask_t, pos_t, _, _ = results["triangle-id"]
    # float and triangle-id store the same float32 vertices: identical results
    assert np.array_equal(mask_f, mask_t)
    assert np.array_equal(pos_f, pos_t)
    assert np.array_equal(ao_f, ao_t)
    # packed moves each vertex by at most half a step per axis: the surface point moves
    # off the exact plane by at most |step| / 2 (for points inside the stored triangle)
    ao_p, mask_p, pos_p, _, rp = results["packed"]
    assert np.array_equal(mask_p, mask_f)
    # (with a box per mesh, the coarsest box's step bounds every pixel's)
    steps = [quantization_step(ext, rp.settings.bits) for *_, ext in rp.packing_boxes(rp.settings)]
    delta = 0.5 * max(float(np.linalg.norm(step)) for step in steps)
    off_plane = np.abs(np.sum((pos_p - pos_f) * nrm_f, axis=-1))[mask_f]
    assert np.quantile(off_plane, 0.99) <= delta + 1e-5, (np.quantile(off_plane, 0.99), delta)
    # AO agrees on average within a small quantization-induced difference
    assert abs(float(ao_p[mask_p].mean() - ao_f[mask_f].mean())) < 0.01
    assert float(np.abs(ao_p - ao_f)[mask_f].mean()) < 0.03


@pytest.mark.parametrize("frame", ["scene", "mesh"])
def test_packed_storage_matches_numpy_mirror(frame):
    """The packed words are bit-identical to wgpu_psrao.packing: in the scene's box
    (the thesis' frame: the id word the id + 1 alone) and in each mesh's own box (its
    index above the id's ID_BITS), for every pixel the raster covers."""
    scene = load_scene()
    for bits in ((11, 11, 10), (1, 1, 30), (16, 8, 8)):
        r, _ = _render(scene, storage="packed", bits=bits, samples=1, steps=1, packing_frame=frame)
        words = r.read_texture("tri_packed")
        tri = r.read_texture("tri_id").astype(np.int64) - 1  # the raster's ids
        covered = tri >= 0
        positions, indices, _ = scene.merged()
        rel = (positions - np.asarray(r.camera.eye)).astype(np.float32)
        boxes = r.packing_boxes(r.settings)
        assert len(boxes) == (1 if frame == "scene" else len(scene.meshes))
        expected = pack_triangles(rel[indices[tri[covered]]], tri[covered], boxes, bits)
        assert np.array_equal(words[covered], expected), bits
        assert np.all(words[~covered] == 0)


def _scattered_scene(n_meshes: int, floor: float = 40.0) -> Scene:
    """Small dense spheres on a large floor: the scene's box is the floor's, each
    sphere's own box a few centimetres."""
    import trimesh

    sph = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    meshes = [Mesh("floor", *plane_arrays(floor))]
    for i in range(n_meshes - 1):
        x = 0.12 * (i % 5) - 0.24
        z = 0.12 * (i // 5) - 0.2
        faces = np.asarray(sph.faces, np.uint32)
        centre = np.array([x, 0.05, z])
        meshes.append(Mesh(f"ball{i}", np.asarray(sph.vertices) + centre, faces))
    cam = Camera((0.0, 0.45, 0.6), (0.0, 0.0, -0.05), (0.0, 1.0, 0.0), 50.0).validate()
    return Scene(cam, meshes, source="<balls>")


def plane_arrays(half: float):
    p = np.array([[-half, 0, -half], [half, 0, -half], [half, 0, half], [-half, 0, half]], float)
    return p, np.array([[0, 2, 1], [0, 3, 2]], np.uint32)


@pytest.mark.parametrize("n_meshes", [6, 21])
def test_packing_box_per_mesh(n_meshes):
    """--packing-frame mesh: each mesh quantized in its own box (from the 16th on, one
    box for the rest), word for word as the numpy mirror packs it, each pixel's ray
    offset its own box's, and the AO of small dense spheres on a large floor as the
    float storage's far more closely than in the scene's one box (whose steps, 4 to
    8 cm, are about a sphere's radius here)."""
    scene = _scattered_scene(n_meshes)
    common = dict(samples=16, steps=16, radius=0.1, width=96, height=72)
    rf, _ = _render(scene, storage="float", **common)
    rs, _ = _render(scene, storage="packed", packing_frame="scene", **common)
    rm, _ = _render(scene, storage="packed", packing_frame="mesh", **common)
    boxes = rm.packing_boxes(rm.settings)
    assert len(boxes) == min(n_meshes, 16)
    assert [b[0] for b in boxes] == sorted(b[0] for b in boxes)
    words = rm.read_texture("tri_packed")
    tri = rm.read_texture("tri_id").astype(np.int64) - 1
    covered = tri >= 0
    positions, indices, _ = scene.merged()
    rel = (positions - np.asarray(rm.camera.eye)).astype(np.float32)
    expected = pack_triangles(rel[indices[tri[covered]]], tri[covered], boxes, rm.settings.bits)
    assert np.array_equal(words[covered], expected)
    mask = rf.surface()[0]
    err_scene = float(np.abs(rs.ao() - rf.ao())[mask].mean())
    err_mesh = float(np.abs(rm.ao() - rf.ao())[mask].mean())
    # (from the 16th mesh on the spheres share one box: less gained)
    assert err_mesh < (0.5 if n_meshes <= 16 else 0.9) * err_scene, (err_mesh, err_scene)
    # a sphere's own box bounds its pixels' ray offset: a tenth of the scene box's here
    offsets = rm.box_offsets(rm.settings)
    assert max(offsets[1:]) < 0.1 * rs.self_offset(rs.settings)
    per_pixel = rm.pixel_offsets(rm.settings)
    assert per_pixel.shape == mask.shape and set(np.unique(per_pixel)) <= set(offsets)


def test_fixed_seed_is_deterministic():
    scene = load_scene()
    a, _ = _render(scene, seed=7, samples=8, steps=8)
    b, _ = _render(scene, seed=7, samples=8, steps=8)
    c, _ = _render(scene, seed=8, samples=8, steps=8)
    assert np.array_equal(a.ao(), b.ao())
    assert np.array_equal(a.image(), b.image())
    assert not np.array_equal(a.ao(), c.ao())


def test_default_scene_shows_occlusion():
    """Creases and contacts are darker than open floor: the picture shows AO."""
    r, _ = _render(load_scene(), samples=16, steps=16)
    mask, pos, normal = r.surface()
    ao = r.ao()
    floor = mask & (normal[..., 1] > 0.99) & (np.abs(pos[..., 1]) < 1e-3)
    open_floor = floor & (pos[..., 2] > 1.2) & (np.abs(pos[..., 0]) < 0.6)
    crease = floor & (pos[..., 2] < -1.3) & (pos[..., 2] > -1.5) & (pos[..., 0] > 1.2)
    assert open_floor.sum() > 5 and crease.sum() > 3
    assert ao[open_floor].mean() > 0.9
    assert ao[crease].mean() < ao[open_floor].mean() - 0.2


def test_only_changed_passes_rerun():
    scene = load_scene()
    r = Renderer(scene, Settings(width=64, height=48, samples=4, steps=4))
    first = r.render()
    assert first.passes == ["triangle", "surface", "ao", "blur_x", "blur_y", "composite"]
    assert r.render().passes == []
    assert r.render(settings=r.settings.replace(radius=0.3)).passes == [
        "ao",
        "blur_x",
        "blur_y",
        "composite",
    ]
    assert r.render(settings=r.settings.replace(view="normal")).passes == ["composite"]
    created = r.pipeline_creations
    r.render(settings=r.settings.replace(samples=9, view="normal"))
    assert r.pipeline_creations == created  # numbers never recompile
    moved = Camera((0.5, 1.5, 4.0), scene.camera.target, scene.camera.up, 45.0)
    assert r.render(camera=moved).passes[0] == "triangle"
