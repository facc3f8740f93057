"""The pygfx bridge: scenes read from a pygfx graph, AO on pygfx's device, the example."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wgpu_psrao import InputError, Settings

gfx = pytest.importorskip("pygfx", reason="the bridge needs pygfx (pip install .[pygfx])")
pytestmark = pytest.mark.gpu

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "pygfx_ao.py"
SIZE = (128, 96)
FLAGS = ["--width", "128", "--height", "96", "--samples", "8", "--steps", "8", "--radius", "0.6"]


def _srgb_to_linear(rgb: np.ndarray) -> np.ndarray:
    c = rgb[..., :3].astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# ----------------------------------------------------------------- the example
@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    """The example, offscreen, and `psrao render` of the scene the bridge saw."""
    tmp = tmp_path_factory.mktemp("pygfx_example")
    png, exp, ref = tmp / "side.png", tmp / "bridge", tmp / "ref"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLE), "-o", str(png), "--export", str(exp), *FLAGS],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    render = ["render", str(exp / "scene.toml"), "--export", str(ref), *FLAGS]
    cli = subprocess.run(
        [sys.executable, "-m", "wgpu_psrao", *render],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert cli.returncode == 0, cli.stderr
    return {"png": png, "exp": exp, "ref": ref, "stdout": proc.stdout}


def test_example_ao_equals_psrao_render_of_the_same_geometry_and_camera(example_run):
    exp, ref = example_run["exp"], example_run["ref"]
    raw, blurred = np.load(exp / "bridge_ao_raw.npy"), np.load(exp / "bridge_ao.npy")
    assert raw.shape == (96, 128) and blurred.dtype == np.float32
    # float tolerance; on lavapipe the two are bit for bit the same
    assert np.abs(raw - np.load(ref / "ao.npy")).max() <= 1e-6
    assert np.abs(blurred - np.load(ref / "ao_blurred.npy")).max() <= 1e-6
    assert (raw < 0.9).mean() > 0.05  # the scene has occlusion to compare
    meta = json.loads((ref / "meta.json").read_text())
    assert meta["settings"]["samples"] == 8 and meta["triangle_count"] > 4000
    assert "pygfx 0.17" in example_run["stdout"]


def test_example_image_is_pygfx_times_the_ao(example_run):
    import imageio.v3 as iio

    exp = example_run["exp"]
    plain, with_ao = np.load(exp / "plain.npy"), np.load(exp / "with_ao.npy")
    ao = np.load(exp / "bridge_ao.npy")
    side = iio.imread(example_run["png"])
    assert side.shape == (96, 2 * 128 + 4, 4)
    assert np.array_equal(side[:, :128], plain) and np.array_equal(side[:, -128:], with_ao)

    open_ = ao == 1.0
    assert (plain[open_] == with_ao[open_]).all(-1).mean() > 0.99
    dark = ao < 0.7
    assert dark.sum() > 100
    lp, lw = _srgb_to_linear(plain).sum(-1), _srgb_to_linear(with_ao).sum(-1)
    assert (lw[dark] < lp[dark]).mean() > 0.99
    # in linear colour the AO pass multiplies: with / plain == ao, up to 8-bit rounding
    sel = (lp > 0.3) & ~open_
    err = np.abs(lw[sel] / lp[sel] - ao[sel])
    assert np.median(err) < 0.01 and np.percentile(err, 95) < 0.05

    # pygfx's own background is where psrao's surface has no geometry
    background = (plain[..., :3] == plain[0, 0, :3]).all(-1)
    mask = np.load(example_run["ref"] / "mask.npy")
    assert background.mean() > 0.05
    assert (background == ~mask).mean() > 0.99


# ------------------------------------------------------------ in this process
def _offscreen(size=SIZE):
    from rendercanvas.offscreen import RenderCanvas

    canvas = RenderCanvas(size=size, pixel_ratio=1)
    return canvas, gfx.WgpuRenderer(canvas, pixel_scale=1, ppaa="none")


PALETTE = np.array(
    [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0], [0, 255, 255], [255, 0, 255]]
)


def _id_scene():
    """Meshes under transformed parents, an instanced mesh and a quad mesh, each with
    a flat colour of the palette (instances share one)."""
    scene = gfx.Scene()
    scene.add(gfx.Background.from_color("#000"))

    def flat(k):
        return gfx.MeshBasicMaterial(color=tuple(PALETTE[k] / 255.0))

    floor = gfx.Mesh(gfx.plane_geometry(6, 6), flat(0))
    floor.local.euler = (-np.pi / 2, 0, 0)
    group = gfx.Group()
    group.local.position = (0.3, 0.0, -0.2)
    group.local.euler = (0, 0.7, 0)
    group.local.scale = (1.2, 0.8, 1.1)
    box = gfx.Mesh(gfx.box_geometry(0.8, 1.0, 0.6), flat(1))
    box.local.position = (-0.9, 0.5, 0)
    knot = gfx.Mesh(gfx.torus_knot_geometry(0.35, 0.1, 64, 8), flat(2))
    knot.local.position = (0.8, 0.8, 0.2)
    group.add(box, knot)
    inst = gfx.InstancedMesh(gfx.box_geometry(0.3, 0.3, 0.3), flat(3), 3)
    for i in range(3):
        m = np.eye(4)
        m[:3, 3] = (-1.2 + 0.45 * i, 0.15, 1.0)
        inst.set_matrix_at(i, m)
    quad_geo = gfx.Geometry(
        positions=np.array([[0, 0, 0], [0.8, 0, 0], [0.8, 0.8, 0], [0, 0.8, 0]], np.float32),
        indices=np.array([[0, 1, 2, 3]], np.int32),
    )
    quad = gfx.Mesh(quad_geo, flat(4))
    quad.local.position = (0.6, 0.05, 1.0)
    hidden = gfx.Mesh(gfx.box_geometry(5, 5, 5), flat(5))
    hidden.visible = False
    scene.add(floor, group, inst, quad, hidden)
    camera = gfx.PerspectiveCamera(55, SIZE[0] / SIZE[1])
    camera.local.position = (0.5, 2.6, 3.6)
    camera.look_at((0, 0.3, 0))
    return scene, camera, {"floor": 0, "box": 1, "knot": 2, "inst": 3, "quad": 4}


def test_the_bridge_sees_each_mesh_where_pygfx_draws_it():
    """Object by object, psrao's triangle storage covers the pixels pygfx paints: world
    transforms (parents, instances), quads, visibility and the camera all agree."""
    from wgpu_psrao.pygfx import PsraoAO

    scene, camera, _ = _id_scene()
    canvas, renderer = _offscreen()
    canvas.request_draw(lambda: renderer.render(scene, camera))
    img = np.asarray(canvas.draw())[..., :3].astype(int)
    dist = ((img[:, :, None, :] - PALETTE[None, None]) ** 2).sum(-1)
    pygfx_ids = np.where(img.sum(-1) < 30, -1, dist.argmin(-1))  # -1: background

    ao = PsraoAO(Settings(storage="triangle-id", samples=1, steps=1, blur=False))
    ao.render(scene, camera, SIZE)
    r = ao.renderer
    names = [m.name for m in r.scene.meshes]
    assert len(names) == 1 + 2 + 3 + 1  # floor, box, knot, 3 instances, quad; not hidden
    tri = r.image_view(r.read_texture("tri_id")).astype(np.int64) - 1
    mesh = np.searchsorted(r.mesh_offsets, tri, side="right") - 1
    colour_of_mesh = np.array([0, 1, 2, 3, 3, 3, 4])
    psrao_ids = np.where(tri < 0, -1, colour_of_mesh[np.clip(mesh, 0, None)])
    agree = psrao_ids == pygfx_ids
    assert agree.mean() > 0.99, f"{(~agree).sum()} pixels differ"
    for k in range(5):  # every mesh is on screen
        assert (psrao_ids == k).sum() > 50


def test_scene_from_pygfx_reads_world_positions_and_quads():
    from wgpu_psrao.pygfx import scene_from_pygfx

    scene, camera, _ = _id_scene()
    s = scene_from_pygfx(scene, camera, SIZE)
    box = next(ob for ob in scene.children if isinstance(ob, gfx.Group)).children[0]
    local = box.geometry.positions.data.astype(np.float64)
    world = local @ box.world.matrix[:3, :3].T + box.world.matrix[:3, 3]
    assert np.allclose(s.meshes[1].positions, world, rtol=0, atol=1e-12)
    quad = s.meshes[-1]
    assert quad.triangle_count == 2 and quad.indices.tolist() == [[0, 1, 2], [0, 2, 3]]
    eye = camera.world.position
    assert np.allclose(s.camera.eye, eye)


def test_the_effect_pass_re_reads_the_graph_only_when_it_changes():
    from wgpu_psrao.pygfx import AOEffectPass

    scene, camera, _ = _id_scene()
    canvas, renderer = _offscreen()
    ao_pass = AOEffectPass(scene, camera, Settings(samples=4, steps=4, radius=0.5))
    renderer.effect_passes = [ao_pass, *renderer.effect_passes]
    canvas.request_draw(lambda: renderer.render(scene, camera))
    first = np.asarray(canvas.draw()).copy()
    assert ao_pass.ao.scene_builds == 1
    assert ao_pass.ao.renderer.device is renderer.device  # pygfx's own device
    before = ao_pass.ao.ao()
    canvas.draw()
    assert ao_pass.ao.scene_builds == 1 and ao_pass.ao.frame.passes == []  # nothing changed
    camera.local.position = (0.0, 3.0, 3.0)
    camera.look_at((0, 0.3, 0))
    canvas.draw()
    assert ao_pass.ao.scene_builds == 1 and "ao" in ao_pass.ao.frame.passes
    scene.children[1].local.position = (0.0, 0.5, 0.0)  # the group moves
    canvas.draw()
    assert ao_pass.ao.scene_builds == 2
    assert not np.array_equal(before, ao_pass.ao.ao())
    ao_pass.strength = 0.0  # no AO: the image is pygfx's own
    ao_pass.ao.renderer.invalidate()
    camera.local.position = (0.5, 2.6, 3.6)
    camera.look_at((0, 0.3, 0))
    scene.children[1].local.position = (0.3, 0.0, -0.2)
    ao_pass.enabled = False
    plain = np.asarray(canvas.draw()).copy()
    ao_pass.enabled = True
    no_ao = np.asarray(canvas.draw()).copy()
    assert np.array_equal(plain, no_ao)
    assert not np.array_equal(first, plain)  # at strength 1 the AO had darkened it
    with pytest.raises(InputError, match="strength"):
        ao_pass.strength = 1.5


def test_cameras_and_scenes_psrao_cannot_take_are_named():
    from wgpu_psrao.pygfx import PsraoAO, camera_from_pygfx, scene_from_pygfx

    scene, camera, _ = _id_scene()
    ortho = gfx.OrthographicCamera(4, 3)
    with pytest.raises(InputError, match="orthographic"):
        camera_from_pygfx(ortho, SIZE)
    squeezed = gfx.PerspectiveCamera(50, 2.0, maintain_aspect=False)
    with pytest.raises(InputError, match="square pixels"):
        camera_from_pygfx(squeezed, (100, 100))
    with pytest.raises(InputError, match=r"no visible gfx\.Mesh"):
        scene_from_pygfx(gfx.Scene(), camera, SIZE)
    bad = gfx.Mesh(
        gfx.Geometry(
            positions=np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], np.float32),
            indices=np.array([[0, 1, 2]], np.int32),
        ),
        gfx.MeshBasicMaterial(),
    )
    scene.add(bad)
    with pytest.raises(InputError, match=r"positions\[7\]: vertex 2 has a NaN"):
        PsraoAO(Settings(samples=1, steps=1)).render(scene, camera, SIZE)
