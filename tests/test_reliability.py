"""Reliability: bad input, device faults, scale limits and long runs."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from wgpu_psrao import Camera, DeviceError, InputError, Renderer, Scene, Settings, load_scene
from wgpu_psrao.cli import build_parser, main, prepare_render
from wgpu_psrao.oracles import plane_triangles
from wgpu_psrao.renderer import POSITION_BYTES
from wgpu_psrao.scene import parse_scene

BAD = Path(__file__).parent / "data" / "bad"
EXPECTED = tomllib.loads((BAD / "EXPECTED.toml").read_text())
TINY = ["--width", "32", "--height", "24", "--samples", "1", "--steps", "1"]


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


# ------------------------------------------------------------------ bad files
def test_corpus_is_complete():
    files = {p.name for p in BAD.iterdir() if p.name != "EXPECTED.toml"}
    assert files == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_mesh_file(tmp_path, capsys, name):
    out = tmp_path / "keep.png"
    out.write_bytes(b"old picture")
    assert main(["render", str(BAD / name), "-o", str(out), *TINY]) == 2
    line = _one_error_line(capsys)
    assert name in line and EXPECTED[name] in line, line
    assert out.read_bytes() == b"old picture"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]  # no temp files left


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_mesh_in_a_scene(tmp_path, capsys, name):
    scene = tmp_path / "s.toml"
    scene.write_text(f'[camera]\n[[mesh]]\npath = "{(BAD / name).as_posix()}"\n')
    assert main(["render", str(scene), "-o", str(tmp_path / "x.png"), *TINY]) == 2
    line = _one_error_line(capsys)
    assert "s.toml: mesh[0].path" in line and EXPECTED[name] in line, line


def test_directories_where_files_are_expected(tmp_path, capsys):
    d = tmp_path / "dir.obj"
    d.mkdir()
    cases = [
        ["render", str(d), "-o", str(tmp_path / "x.png")],
        ["render", str(tmp_path), "-o", str(tmp_path / "x.png")],
        ["render", "-o", str(d)],
        ["render", "-o", str(tmp_path / "x.png"), "--settings", str(tmp_path)],
    ]
    for argv in cases:
        assert main(argv) == 2
        assert "directory" in _one_error_line(capsys)


@pytest.mark.skipif(not Path("/proc/self/mem").exists(), reason="needs Linux /proc")
def test_unreadable_files(tmp_path, capsys):
    # Root reads anything chmod forbids; /proc/self/mem fails a plain read() with EIO.
    for name in ("x.obj", "x.toml", "s.toml"):
        (tmp_path / name).symlink_to("/proc/self/mem")
    assert main(["render", str(tmp_path / "x.obj"), "-o", str(tmp_path / "a.png")]) == 2
    assert "cannot read" in _one_error_line(capsys)
    assert main(["render", str(tmp_path / "x.toml"), "-o", str(tmp_path / "a.png")]) == 2
    assert "cannot read" in _one_error_line(capsys)
    assert (
        main(["render", "-o", str(tmp_path / "a.png"), "--settings", str(tmp_path / "s.toml")]) == 2
    )
    assert "cannot read" in _one_error_line(capsys)


@pytest.mark.gpu
def test_partly_degenerate_mesh_warns_and_renders(tmp_path, capsys):
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n")
    with pytest.warns(UserWarning, match="m.obj: dropped 1 degenerate triangle"):
        assert main(["render", str(mesh), "-o", str(tmp_path / "x.png"), *TINY]) == 0


def test_bad_settings_file(tmp_path, capsys):
    f = tmp_path / "s.toml"
    for text, culprit in [
        ("[settings]\nsamples = 'many'\n", "samples"),
        ("[settings]\nbits = [16, 16, 16]\n", "bits"),
        ("[settings]\nwibble = 1\n", "wibble"),
        ("samples = \n", "TOML syntax"),
    ]:
        f.write_text(text)
        assert main(["render", "-o", str(tmp_path / "x.png"), "--settings", str(f)]) == 2
        line = _one_error_line(capsys)
        assert "s.toml" in line and culprit in line, line


# -------------------------------------------------------- property-based input
_json = st.recursive(
    st.none() | st.booleans() | st.integers(-10, 10) | st.floats() | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)
_keys = st.sampled_from(["camera", "mesh", "effects", "light", "settings", "eye", "x"])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.dictionaries(_keys, _json, max_size=5),
    st.dictionaries(
        st.sampled_from(["eye", "target", "up", "fov_y"]),
        st.lists(st.floats(), min_size=0, max_size=4) | st.floats() | st.integers(),
        max_size=4,
    ),
    st.lists(
        st.dictionaries(
            st.sampled_from(
                ["primitive", "size", "radius", "translate", "scale", "rotate", "sections"]
            ),
            st.sampled_from(["box", "sphere", "plane", "torus", "cone"])
            | st.floats(-3, 3)
            | st.lists(st.floats(-3, 3), max_size=4)
            | st.integers(-2, 70),
            max_size=5,
        ),
        max_size=3,
    ),
)
# found by hypothesis: a coordinate that underflows when squared (numpy raised under
# the tests' strict floating-point errors)
@example(raw={}, camera={"eye": [0.0, 1.0, 1.6238887746914604e-295]}, meshes=[])
def test_scene_parser_accepts_or_names_the_problem(tmp_path_factory, raw, camera, meshes):
    data = dict(raw)
    if camera or "camera" not in data:
        data["camera"] = camera
    if meshes:
        data["mesh"] = meshes
    try:
        scene = parse_scene(data, "p.toml", tmp_path_factory.getbasetemp())
    except InputError as e:
        assert str(e).startswith("p.toml"), str(e)
        assert "\n" not in str(e)
    else:
        assert scene.triangle_count > 0
        for m in scene.meshes:
            assert np.all(np.isfinite(m.positions))


_flags = st.sampled_from(
    [
        "--samples",
        "--steps",
        "--radius",
        "--bits",
        "--storage",
        "--falloff",
        "--seed",
        "--view",
        "--width",
    ]
)
_values = st.one_of(
    st.integers(-5, 2000).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(str),
    st.text(max_size=8),
    st.sampled_from(["packed", "float", "none", "11,11,10", "1,1,30", "8,8", "0x10", "ao", ""]),
)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_flags, _values), max_size=4))
def test_flags_accept_or_name_the_flag(tmp_path_factory, pairs):
    argv = ["render", "-o", str(tmp_path_factory.getbasetemp() / "x.png")]
    for flag, value in pairs:
        argv += [flag, value]
    try:
        args = build_parser().parse_args(argv)
        job = prepare_render(args)
    except InputError as e:
        msg = str(e)
        assert "\n" not in msg
        assert any(flag in msg for flag, _ in pairs) or "argument" in msg or "expected" in msg, msg
    else:
        s = job["settings"]
        assert 1 <= s.samples <= 1024 and sum(s.bits) <= 32 and s.radius > 0


# -------------------------------------------------------------- device faults
def test_no_adapter_is_one_clear_message(tmp_path):
    env = {
        **os.environ,
        "VK_ICD_FILENAMES": str(tmp_path / "none.json"),
        "WGPU_BACKEND_TYPE": "Vulkan",
    }
    env.pop("VK_DRIVER_FILES", None)
    proc = subprocess.run(
        [sys.executable, "-m", "wgpu_psrao", "render", "-o", str(tmp_path / "x.png"), *TINY],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 3, proc.stderr
    assert "no GPU adapter" in proc.stderr and "mesa-vulkan-drivers" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "x.png").exists()


@pytest.mark.gpu
def test_without_primitive_index_the_flat_id_fallback_gives_the_same_frame():
    from wgpu_psrao.gpu import create_context

    scene = load_scene()
    s = Settings(width=48, height=36, samples=4, steps=4)
    plain = Renderer(scene, s, context=create_context(without_features=("primitive-index",)))
    assert not plain.ctx.has_primitive_index
    plain.render(outputs=("ao",))
    main_path = Renderer(scene, s)
    assert main_path.ctx.has_primitive_index
    main_path.render(outputs=("ao",))
    assert np.array_equal(plain.read_texture("tri_packed"), main_path.read_texture("tri_packed"))
    assert np.array_equal(plain.ao(), main_path.ao())


@pytest.mark.gpu
def test_wgsl_error_names_file_and_line(monkeypatch):
    from wgpu_psrao import shaders
    from wgpu_psrao.gpu import get_context

    original = shaders.read_source.__wrapped__

    def broken(name):
        text = original(name)
        if name == "lib_math.wgsl":
            text = text.replace("return (bitcast<u32>(x)", "return (bitcast<u32>(y)")
        return text

    monkeypatch.setattr(shaders, "read_source", broken)
    with pytest.raises(DeviceError) as info:
        shaders.compile_shader(get_context().device, "surface_pass.wgsl", {"STORAGE": "packed"})
    msg = str(info.value)
    line = next(
        i for i, t in enumerate(original("lib_math.wgsl").splitlines(), 1) if "bitcast<u32>(x)" in t
    )
    assert f"lib_math.wgsl:{line}" in msg and "y" in msg, msg


@pytest.mark.gpu
def test_lost_device_is_a_clear_error():
    from wgpu_psrao.gpu import create_context

    ctx = create_context()
    r = Renderer(load_scene(), Settings(width=32, height=24, samples=1, steps=1), context=ctx)
    r.render()
    ctx.device.destroy()
    with pytest.raises(DeviceError, match="lost"):
        r.render(settings=r.settings.replace(seed=5))


# ----------------------------------------------------------------------- scale
@pytest.mark.gpu
def test_scene_over_the_buffer_limit_is_refused_naming_the_limit():
    from wgpu_psrao.gpu import create_context

    ctx = create_context(limits={"max-storage-buffer-binding-size": 1 << 20})
    tris = plane_triangles(10.0, divisions=250)  # 125k triangles: 1.4 MiB of indices
    scene = Scene.from_triangles(tris, Camera((0, 5, 5), (0, 0, 0), (0, 1, 0), 45.0))
    with pytest.raises(InputError, match="max-storage-buffer-binding-size of 1 MiB"):
        Renderer(scene, Settings(width=32, height=24), context=ctx)


@pytest.mark.gpu
def test_a_soup_over_the_limit_is_welded_and_renders():
    from wgpu_psrao.gpu import create_context

    ctx = create_context(limits={"max-storage-buffer-binding-size": 1 << 20})
    tris = plane_triangles(10.0, divisions=60)  # 7200 triangles, 21600 soup vertices: 253 KiB
    cam = Camera((0, 5, 5), (0, 0, 0), (0, 1, 0), 45.0)
    big = np.concatenate([tris + np.array([0.0, 0.01 * k, 0.0]) for k in range(5)])  # 1.2 MiB
    soup = Scene.from_triangles(big, cam)
    limit = ctx.limits["max-storage-buffer-binding-size"]
    assert soup.meshes[0].positions.shape[0] * POSITION_BYTES > limit
    r = Renderer(soup, Settings(width=32, height=24, samples=2, steps=2), context=ctx)
    assert r._positions64.shape[0] == 5 * 61 * 61  # shared grid vertices only
    r.render(outputs=("ao", "surface"))
    ref = Renderer(soup, Settings(width=32, height=24, samples=2, steps=2))
    ref.render(outputs=("ao", "surface"))
    assert np.array_equal(
        r.read_texture("tri_packed")[..., 3], ref.read_texture("tri_packed")[..., 3]
    )
    assert np.array_equal(r.surface()[1], ref.surface()[1])


@pytest.mark.gpu
def test_image_over_the_texture_limit_is_refused():
    from wgpu_psrao.gpu import create_context

    ctx = create_context(limits={"max-texture-dimension-2d": 256})
    r = Renderer(load_scene(), Settings(width=300, height=20, samples=1, steps=1), context=ctx)
    with pytest.raises(
        InputError,
        match=r"300x20 \(306x26 with the 3-texel guard band\) exceeds this device's "
        r"max-texture-dimension-2d 256",
    ):
        r.render()
    assert not any(n in r.res for n in ("color", "ao", "tri_packed"))  # nothing allocated


@pytest.mark.gpu
@pytest.mark.slow
def test_five_million_triangles_render():
    from wgpu_psrao.scene import Mesh

    n = 1582  # an indexed grid: 2 * 1582^2 = 5.005M triangles, 2.5M shared vertices
    g = np.linspace(-5.0, 5.0, n + 1)
    xx, zz = np.meshgrid(g, g, indexing="xy")
    positions = np.stack([xx.ravel(), np.zeros(xx.size), zz.ravel()], axis=1)
    i = np.arange(n)
    a = (i[None, :] + (n + 1) * i[:, None]).ravel()
    quads = np.stack([a, a + n + 1, a + 1, a + 1, a + n + 1, a + n + 2], axis=1)
    mesh = Mesh("grid", positions, quads.reshape(-1, 3).astype(np.uint32))
    scene = Scene(Camera((0, 5, 5), (0, 0, 0), (0, 1, 0), 45.0).validate(), [mesh])
    assert scene.triangle_count >= 5_000_000
    r = Renderer(scene, Settings(width=32, height=24, samples=2, steps=2, storage="triangle-id"))
    r.render(outputs=("ao", "surface"))
    mask, _, _ = r.surface()
    assert mask.mean() > 0.5 and np.all(r.ao()[mask] == 1.0)


# ------------------------------------------------------------------- long runs
@pytest.mark.gpu
def test_soak_holds_steady():
    """Changing settings and a resize every 50 frames: nothing is allocated per frame,
    pipelines stop being created once every variant was seen, host memory is flat."""
    from wgpu_psrao.soak import soak

    report = soak(frames=300, resize_every=50, size=(24, 18))
    assert report["pipelines_after_warmup"] == report["pipelines_at_end"]
    assert report["allocations_between_resizes"] == 0
    assert report["gpu_bytes_spread"] == 0
    # 200 measured frames: a leak of even 20 KiB per frame would show
    assert report["rss_growth_mib"] < 4, report


def test_huge_camera_coordinates_are_named_not_overflowed(tmp_path):
    # found by hypothesis: an eye at 1.34e154 overflowed a float64 norm
    for eye in ([0.0, 0.0, 1.3407807929942597e154], [1e308, -1e308, 1e308], [0, 0, 1e19]):
        with pytest.raises(InputError, match=r"camera\.eye: coordinates must be within"):
            parse_scene(
                {"camera": {"eye": eye}, "mesh": [{"primitive": "box"}]}, "p.toml", tmp_path
            )
    scene = parse_scene(
        {"camera": {"eye": [0, 0, 1e17]}, "mesh": [{"primitive": "box"}]}, "p", tmp_path
    )
    assert np.all(np.isfinite(scene.camera.basis()[2]))
