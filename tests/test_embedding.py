"""psrao inside another program: its own wgpu device, outputs as GPU textures, numpy scenes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from wgpu_psrao import Camera, DeviceError, InputError, Renderer, Scene, Settings, load_scene
from wgpu_psrao.renderer import GPU_OUTPUTS

SMALL = Settings(width=64, height=48, samples=4, steps=4)
CAM = Camera((0.0, 1.0, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0)
QUAD = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float64)
QUAD_IDX = np.array([[0, 1, 2], [1, 3, 2]])


def _plain_device(**limits):
    """A device as an application makes it (wgpu-py gives it the adapter's limits unless
    ``limits`` asks for others)."""
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync()
    return adapter.request_device_sync(label="app", required_limits=limits)


# ------------------------------------------------------------------ from_arrays
def test_from_arrays_applies_each_model_matrix_in_float64():
    m = np.eye(4)
    m[:3, :3] = [[0, -2, 0], [2, 0, 0], [0, 0, 2]]  # rotate 90 deg about z, scale 2
    m[:3, 3] = [1e6, 0.5, -3.0]
    scene = Scene.from_arrays(
        [QUAD, QUAD.astype(np.float32)], [QUAD_IDX, QUAD_IDX.astype(np.uint16)], [np.eye(4), m],
        camera=CAM,
    )  # fmt: skip
    assert [mm.name for mm in scene.meshes] == ["mesh0", "mesh1"]
    assert np.array_equal(scene.meshes[0].positions, QUAD)
    expect = np.array(
        [[1e6, 0.5, -3.0], [1e6, 2.5, -3.0], [1e6 - 2, 0.5, -3.0], [1e6 - 2, 2.5, -3]]
    )
    assert np.array_equal(scene.meshes[1].positions, expect)
    assert scene.triangle_count == 4 and scene.meshes[1].indices.dtype == np.uint32
    positions, indices, _ = scene.merged()
    assert indices.max() == 7 and positions.dtype == np.float64


def test_from_arrays_without_camera_frames_the_scene_like_a_mesh_file(tmp_path):
    obj = tmp_path / "q.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    from_file = load_scene(obj)
    from_arrays = Scene.from_arrays(QUAD, QUAD_IDX)
    assert from_arrays.camera == from_file.camera
    assert from_arrays.settings == from_file.settings


@pytest.mark.parametrize(
    "kw, culprit, what",
    [
        (dict(positions=QUAD[:, :2]), "positions", "shape (V, 3)"),
        (dict(positions=QUAD.astype(complex)), "positions", "dtype"),
        (dict(positions=QUAD.astype(bool)), "positions", "dtype"),
        (dict(positions=np.where(QUAD == 1, np.nan, QUAD)), "positions", "NaN or infinite"),
        (dict(positions=np.where(QUAD == 1, np.inf, QUAD)), "positions", "NaN or infinite"),
        (dict(positions=QUAD[:0]), "positions", "empty"),
        (dict(positions=[]), "positions", "empty"),
        (dict(indices=QUAD_IDX + 2), "indices", "out of range"),
        (dict(indices=QUAD_IDX - 1), "indices", "out of range"),
        (dict(indices=QUAD_IDX.astype(np.float32)), "indices", "dtype"),
        (dict(indices=QUAD_IDX.ravel()), "indices", "shape (T, 3)"),
        (dict(indices=QUAD_IDX[:0]), "indices", "no triangles"),
        (dict(indices=np.array([[0, 0, 1]])), "mesh", "degenerate"),
        (dict(matrices=np.zeros((4, 4))), "matrices", "affine"),
        (dict(matrices=np.diag([1.0, 0.0, 1.0, 1.0])), "matrices", "singular"),
        (dict(matrices=np.full((4, 4), np.nan)), "matrices", "NaN or infinite"),
        (dict(matrices=np.eye(3)), "matrices", "shape (4, 4)"),
        (dict(matrices=[np.eye(4), np.eye(4)]), "matrices", "2 matrices for 1 meshes"),
        (dict(positions=[QUAD, QUAD], indices=[QUAD_IDX]), "indices", "1 arrays for 2"),
        (dict(positions=[QUAD, QUAD], indices=[QUAD_IDX, QUAD_IDX + 9]), "indices[1]", "range"),
        (dict(positions=[QUAD, QUAD[:, :2]], indices=[QUAD_IDX] * 2), "positions[1]", "shape"),
        (dict(camera=Camera((0, 0, 0), (0, 0, 0))), "camera.target", "differ"),
        (dict(camera="front"), "camera", "Camera"),
    ],
)
def test_from_arrays_names_the_array_and_what_is_wrong(kw, culprit, what):
    args = {"positions": QUAD, "indices": QUAD_IDX, "camera": CAM, **kw}
    with warnings.catch_warnings(), pytest.raises(InputError) as info:
        warnings.simplefilter("error")
        Scene.from_arrays(args.pop("positions"), args.pop("indices"), **args)
    msg = str(info.value)
    assert msg.startswith(culprit + ":") or msg.startswith(culprit + " "), msg
    assert what in msg and "\n" not in msg, msg


def test_from_arrays_messages_are_the_file_loaders():
    """The same checks as for a mesh file: the bad-file corpus' texts apply to arrays."""
    cases = {
        "NaN or infinite": dict(positions=np.where(QUAD == 1, np.nan, QUAD)),
        "out of range": dict(indices=QUAD_IDX + 2),
        "no triangles": dict(indices=QUAD_IDX[:0]),
        "degenerate": dict(positions=np.zeros((4, 3))),
    }
    for text, kw in cases.items():
        args = {"positions": QUAD, "indices": QUAD_IDX, **kw}
        with pytest.raises(InputError, match=text):
            Scene.from_arrays(args["positions"], args["indices"], camera=CAM)


def test_degenerate_triangles_are_dropped_with_a_warning():
    idx = np.vstack([QUAD_IDX, [[0, 0, 1]]])
    with pytest.warns(UserWarning, match="dropped 1 degenerate"):
        scene = Scene.from_arrays(QUAD, idx, camera=CAM)
    assert scene.triangle_count == 2


@pytest.mark.gpu
def test_a_scene_from_arrays_renders_as_the_same_scene_from_a_file(tmp_path):
    """The default scene's merged meshes handed over as arrays give the same AO."""
    scene = load_scene()
    arrays = Scene.from_arrays(
        [m.positions for m in scene.meshes],
        [m.indices for m in scene.meshes],
        camera=scene.camera,
        settings=scene.settings,
    )
    a, b = Renderer(scene, SMALL), Renderer(arrays, SMALL)
    a.render(outputs=("ao",))
    b.render(outputs=("ao",))
    assert np.array_equal(a.ao(), b.ao())


# ------------------------------------------------------------------ own device
@pytest.mark.gpu
def test_renders_on_the_callers_device_and_hands_out_its_textures():
    import wgpu

    device = _plain_device()
    r = Renderer(load_scene(), SMALL, device=device)
    assert r.device is device and r.ctx.device is device
    r.render(outputs=("image", "ao", "surface"))
    ao = r.texture("ao")
    assert isinstance(ao, wgpu.GPUTexture) and ao.format == "r32float"
    assert tuple(ao.size) == (64, 48, 1)
    usage = wgpu.TextureUsage
    for name in GPU_OUTPUTS:
        if name == "ao_full":  # made only with --ao-resolution half: below
            with pytest.raises(InputError, match="ao-resolution half"):
                r.texture(name)
            continue
        tex = r.texture(name)
        assert tex.usage & usage.TEXTURE_BINDING and tex.usage & usage.COPY_SRC, name
        assert tex.usage & usage.STORAGE_BINDING, name
    assert r.texture("image").format == "rgba8unorm"
    assert r.texture("position").format == "rgba32float"

    # The caller's own shader, on its device, reads psrao's texture with no host copy.
    code = """
    @group(0) @binding(0) var ao: texture_2d<f32>;
    @group(0) @binding(1) var<storage, read_write> out: array<f32>;
    @compute @workgroup_size(8, 8)
    fn main(@builtin(global_invocation_id) g: vec3u) {
        let size = textureDimensions(ao);
        if (g.x >= size.x || g.y >= size.y) { return; }
        out[g.y * size.x + g.x] = 1.0 - textureLoad(ao, vec2i(g.xy), 0).x;
    }
    """
    buf = device.create_buffer(
        size=64 * 48 * 4, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
    )
    pipeline = device.create_compute_pipeline(
        layout="auto", compute={"module": device.create_shader_module(code=code)}
    )
    group = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": ao.create_view()},
            {"binding": 1, "resource": {"buffer": buf, "offset": 0, "size": buf.size}},
        ],
    )
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    cp.dispatch_workgroups(8, 6, 1)
    cp.end()
    device.queue.submit([enc.finish()])
    occlusion = np.frombuffer(device.queue.read_buffer(buf), np.float32).reshape(48, 64)
    expect = 1.0 - r.ao()
    assert np.array_equal(occlusion, expect)
    assert (expect > 0).mean() > 0.05  # the default scene has occlusion to see

    # --ao-resolution half: the AO's own textures on its half grid, ao_full the image's
    r.render(settings=SMALL.replace(ao_resolution="half"), outputs=("ao",))
    full = r.texture("ao_full")
    assert tuple(full.size) == (64, 48, 1) and tuple(r.texture("ao").size) == (32, 24, 1)
    assert full.usage & usage.TEXTURE_BINDING and full.usage & usage.STORAGE_BINDING


@pytest.mark.gpu
def test_the_own_device_renders_what_psraos_device_renders():
    scene = load_scene()
    own = Renderer(scene, SMALL, device=_plain_device())
    mine = Renderer(scene, SMALL)
    assert own.device is not mine.device
    own.render(outputs=("ao",))
    mine.render(outputs=("ao",))
    assert np.array_equal(own.ao(), mine.ao())


@pytest.mark.gpu
def test_texture_names_what_the_last_render_did_not_make():
    r = Renderer(load_scene(), SMALL)
    with pytest.raises(InputError, match="made no 'ao'"):
        r.texture("ao")  # nothing rendered yet
    r.render(outputs=("ao",))
    r.texture("ao_blurred")
    with pytest.raises(InputError, match="made no 'image'"):
        r.texture("image")
    with pytest.raises(InputError, match="unknown output 'depth'"):
        r.texture("depth")


@pytest.mark.gpu
def test_a_device_short_of_a_limit_gets_a_device_error_naming_it():
    # WebGPU's default 32 bytes per sample cannot hold the float storage's 4 targets,
    # which the fragment stage writes with --store-pass fragment.
    device = _plain_device(**{"max-color-attachment-bytes-per-sample": 32})
    fragment = SMALL.replace(storage="float", store_pass="fragment")
    with pytest.raises(DeviceError) as info:
        Renderer(load_scene(), fragment, device=device)
    msg = str(info.value)
    assert "max-color-attachment-bytes-per-sample is 32, needs 52" in msg and "\n" not in msg
    assert "--store-pass resolve" in msg and "storage 'packed'" in msg
    # the resolve (the raster writes the 4-byte id) runs on that device; switching
    # to the fragment stage's storage later is refused too
    r = Renderer(load_scene(), SMALL.replace(storage="float"), device=device)
    r.render(outputs=("ao",))
    with pytest.raises(DeviceError, match="max-color-attachment-bytes-per-sample"):
        r.render(fragment, outputs=("ao",))

    device = _plain_device(
        **{"max-storage-textures-per-shader-stage": 1, "max-compute-workgroup-size-y": 4}
    )
    with pytest.raises(DeviceError) as info:
        Renderer(load_scene(), SMALL, device=device)
    msg = str(info.value)
    # the surface pass writes the point, the normal and the packed storage it resolves
    assert "max-storage-textures-per-shader-stage is 1, needs 3 (the surface pass)" in msg
    assert "max-compute-workgroup-size-y is 4, needs 8" in msg


def test_not_a_device_is_refused():
    with pytest.raises(DeviceError, match=r"expected a wgpu\.GPUDevice"):
        Renderer(Scene.from_arrays(QUAD, QUAD_IDX, camera=CAM), SMALL, device="gpu0")
