"""End to end through the whole pipeline: analytic scenes, self-intersection, scale and
distance invariance, garbage in the triangle storage. Tolerances: z_bound(n) sigma with
sigma = sqrt(sum p (1 - p) / N) / pixels, plus bias bounds computed in tests/robust_scenes.py."""

from __future__ import annotations

import math

import numerics_ref as ref
import numpy as np
import pytest
import robust_scenes as S
from robust_common import gpu

from wgpu_psrao import oracles
from wgpu_psrao.camera import Camera
from wgpu_psrao.renderer import Renderer
from wgpu_psrao.scene import Scene
from wgpu_psrao.settings import Settings

pytestmark = gpu

STORAGES = ["float", "triangle-id", "packed"]
N_TESTS = 33  # analytic-scene comparisons in this module (Bonferroni)


def check_case(case, storage, **kw):
    """Render an analytic case: measured occlusion, oracle range +- tolerance, pixels, ok."""
    measured, (lo, hi), tol, npix = S.evaluate(case, storage, N_TESTS, **kw)
    ok = npix >= 200 and lo - tol <= measured <= hi + tol
    return {"measured": measured, "range": (lo - tol, hi + tol), "pixels": npix, "ok": ok}


def assert_matches(case, storage, **kw):
    got = check_case(case, storage, **kw)
    assert got["pixels"] >= 200, f"only {got['pixels']} pixels see their whole occluder"
    assert got["ok"], got


@pytest.mark.parametrize("storage", STORAGES)
def test_floor_beside_wall(storage):
    # catches: uniform (not cosine) weighting, double cosine, missing last march step
    assert_matches(S.floor_wall_case(), storage)


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("alpha", [60, 90, 120])
def test_v_groove(storage, alpha):
    # catches: uniform (not cosine) weighting; an origin offset along the ray instead of the
    # normal is NOT caught here (docs/robustness.md), test_lone_plane_zero_occlusion catches it
    assert_matches(S.groove_case(alpha), storage)


@pytest.mark.parametrize("storage", STORAGES)
def test_ceiling(storage):
    # catches: uniform instead of cosine weighting (oracle 1 - c instead of 1 - c^2)
    assert_matches(S.ceiling_case(), storage)


# The hierarchical march on the same oracles (cap 256: no direction is cut short).
@pytest.mark.parametrize("storage", STORAGES)
def test_floor_beside_wall_hierarchical(storage):
    assert_matches(S.floor_wall_case(), storage, march="hierarchical")


@pytest.mark.parametrize("storage", ["float", "packed"])
def test_fine_floor_beside_wall_hierarchical(storage):
    # catches: an open front surface (triangles about a texel: rays cross triangles no
    # texel stores) and risers left open between neighbouring texels' planes
    assert_matches(S.floor_wall_case(fine=True), storage, march="hierarchical")


@pytest.mark.parametrize("alpha", [60, 90, 120])
def test_v_groove_hierarchical(alpha):
    assert_matches(S.groove_case(alpha), "float", march="hierarchical")


def test_ceiling_hierarchical():
    assert_matches(S.ceiling_case(), "float", march="hierarchical")


# The slice estimator (--estimator slices) on the same oracles: every slice tests its
# taps' triangles against 32 directions, so its error per slice is at most a binary
# direction's and the tolerance (from --samples as directions) holds for it too.
@pytest.mark.parametrize("alpha", [60, 90, 120])
def test_v_groove_slices(alpha):
    assert_matches(S.groove_case(alpha), "float", estimator="slices", samples=32, steps=64)


@pytest.mark.parametrize("storage", ["float", "packed"])
def test_floor_beside_wall_slices(storage):
    assert_matches(S.floor_wall_case(), storage, estimator="slices", samples=32, steps=64)


def test_floor_beside_wall_of_huge_triangles_slices():
    # catches: clipping a chord to the radius by the roots of |a + s d|^2 = R^2, which
    # cancels to noise where its triangle reaches 1e4 R away (the floor, the wall)
    c = S.floor_wall_case()
    floor = oracles.quad_grid_triangles((0, 0, -1e4), (0, 0, 2e4), (1e4, 0, 0), 1)
    wall = S.wind([(0, 0, -3e4), (0, 0, 3e4), (0, 3e4, 0)], np.array([1.0, 0, 0]))
    c.tris = np.concatenate([floor, wall[None]])
    assert_matches(c, "float", estimator="slices", samples=32, steps=64)


# The lattice directions (--directions lattice; the hierarchical march's above take it
# by default) through the linear march, on the same oracles: cosine-weighted through
# the disk map as R2's are. catches (the ceiling): lattice coordinates not divided by
# n (a pixel's points all one direction). A shift confined to part of the
# cell stays within these tolerances (the pixels' shifts still differ):
# tests/test_lattice.py checks the cell's coverage and the shader exactly.
@pytest.mark.parametrize("case", ["floor_wall", "ceiling", "groove90"])
def test_lattice_directions_on_the_oracles(case):
    made = {
        "floor_wall": S.floor_wall_case,
        "ceiling": S.ceiling_case,
        "groove90": lambda: S.groove_case(90),
    }[case]()
    assert_matches(made, "float", directions="lattice")


def test_groove_quadrature_tends_to_infinite_oracle():
    for a in (60, 90, 120):
        o, err = ref.groove_occlusion(1e-6, math.radians(a), 1.0, 0.0, n=1200)
        assert abs(o - oracles.v_groove_occlusion(math.radians(a))) <= err + 2e-3


# ---------------------------------------------------------------- self-intersection
def tilted_plane(D):
    n = np.array([0.3, 0.9, 0.2])
    n /= np.linalg.norm(n)
    e1 = np.cross(n, [0, 0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    size = 400.0 * D
    tris = oracles.quad_grid_triangles(-0.5 * size * (e1 + e2), size * e1, size * e2, 4)
    return tris, n, e1


PLANE_MODES = [
    ("float", None),
    ("triangle-id", None),
    ("packed", (11, 11, 10)),
    ("packed", (6, 6, 6)),
    ("packed", (3, 3, 2)),
]


def lone_plane_occlusion(storage, bits, march="linear", guard_band=-1):
    """Per (distance, elevation): (pixels seeing the plane, pixels with AO < 1)."""
    r, out = None, {}
    for D in (1e-2, 1.0, 1e2, 1e4):
        tris, n, e1 = tilted_plane(D)
        for elev in (30.0, 2.0):
            el = math.radians(elev)
            eye = D * (math.sin(el) * n + math.cos(el) * e1)
            cam = Camera(eye=tuple(eye), target=(0, 0, 0), up=tuple(n), fov_y=60)
            s = Settings(
                width=64,
                height=48,
                storage=storage,
                bits=bits or (11, 11, 10),
                samples=16,
                steps=32,
                radius=0.2 * D,
                blur=False,
                march=march,
                guard_band=guard_band,
            )
            scene = Scene.from_triangles(tris, cam)
            if r is None:
                r = Renderer(scene, s)
            else:
                r.set_scene(scene)
            r.render(settings=s, camera=cam, outputs=("ao", "surface"))
            mask = r.surface()[0]
            ao = r.ao()
            out[(D, elev)] = (int(mask.sum()), int((ao[mask] != 1.0).sum()))
    return out


@pytest.mark.parametrize("storage,bits", PLANE_MODES, ids=lambda v: str(v))
def test_lone_plane_zero_occlusion(storage, bits):
    # catches: a fixed t-epsilon / no normal offset (self-hits at grazing views and far away)
    for (D, elev), (seen, occluded) in lone_plane_occlusion(storage, bits).items():
        assert seen > 100
        assert occluded == 0, (D, elev, occluded)


@pytest.mark.parametrize("storage,bits", PLANE_MODES, ids=lambda v: str(v))
def test_lone_plane_zero_occlusion_hierarchical(storage, bits):
    # catches: patches that self-intersect (a neighbour's plane, quantized, crossed by a
    # grazing ray from an offset origin) or riser hits between coplanar texels
    # Without a guard band: with one, at (3, 3, 2) bits and 2 degrees one pixel of the
    # hierarchical march self-occludes (docs/robustness.md, known limits).
    march = "hierarchical"
    for (D, elev), (seen, occluded) in lone_plane_occlusion(storage, bits, march, 0).items():
        assert seen > 100
        assert occluded == 0, (D, elev, occluded)


# ---------------------------------------------------------------- invariance
def floor_wall_render(
    scale=1.0, shift=(0.0, 0.0, 0.0), storage="float", r=None, march="linear", estimator="rays"
):
    c = S.floor_wall_case()
    sh = np.asarray(shift)
    tris = c.tris * scale + sh
    cam = Camera(
        eye=tuple(np.asarray(c.cam.eye) * scale + sh),
        target=tuple(np.asarray(c.cam.target) * scale + sh),
        up=c.cam.up,
        fov_y=c.cam.fov_y,
    )
    s = Settings(
        width=S.W,
        height=S.H,
        storage=storage,
        samples=32,
        steps=64,
        radius=c.radius * scale,
        blur=False,
        march=march,
        estimator=estimator,
    )
    scene = Scene.from_triangles(tris, cam)
    if r is None:
        r = Renderer(scene, s)
    else:
        r.set_scene(scene)
    r.render(settings=s, camera=cam, outputs=("ao", "surface"))
    return r, r.ao().astype(np.float64), r.surface()[0]


def ao_difference(a, b, mask, samples=32):
    """Both estimate the same A per pixel with the same directions: differences are
    flips of single directions; the means must agree within two independent sigmas.
    Returns (|difference of the means|, allowed)."""
    p = 1 - 0.5 * (a[mask] + b[mask])
    sigma = math.sqrt(2 * np.sum(p * (1 - p)) / samples) / mask.sum()
    return float(abs(a[mask].mean() - b[mask].mean())), float(ref.z_bound(6) * sigma)


def same_ao(a, b, mask, samples=32):
    diff, allowed = ao_difference(a, b, mask, samples)
    return diff <= allowed


def compare_renders(storage, scales=(), shifts=(), march="linear", estimator="rays"):
    """The floor beside a wall at scale 1, then scaled / shifted: per variant the
    fraction of pixels with the same coverage, whether the AO is bit-identical on the
    pixels both cover, and (|difference of the mean AO|, allowed)."""
    kw = {"storage": storage, "march": march, "estimator": estimator}
    r, a, m = floor_wall_render(**kw)
    out = {}
    for k in scales:
        r, b, m2 = floor_wall_render(k, r=r, **kw)
        mm = m & m2
        out[k] = ((m == m2).mean(), bool(np.array_equal(a[mm], b[mm])), ao_difference(a, b, mm))
    for shift in shifts:
        r, b, m2 = floor_wall_render(shift=shift, r=r, **kw)
        mm = m & m2
        out[shift] = ((m == m2).mean(), bool(np.array_equal(a[mm], b[mm])), ao_difference(a, b, mm))
    return out


SCALES = (1024.0, 1000.0, 1e-3)
SHIFTS = ((1e4, -3e3, 5e4), (123456.789, 0.0, -98765.4321), (1e6, 1e6, 1e6))


# the slice estimator (--estimator slices) marches linearly
MARCHES = [("linear", "rays"), ("hierarchical", "rays"), ("linear", "slices")]


@pytest.mark.parametrize("march, estimator", MARCHES)
@pytest.mark.parametrize("storage", ["float", "packed"])
def test_scale_invariance(storage, march, estimator):
    # catches: an absolute epsilon anywhere (offset, det, t range, pyramid margins,
    # the slice estimator's chord clipping)
    cmp = compare_renders(storage, scales=SCALES, march=march, estimator=estimator)
    for k, (covered, identical, (diff, allowed)) in cmp.items():
        assert covered > 0.99, k
        if k == 1024.0:  # a power of two scales every float operation exactly
            assert identical, k
        assert diff <= allowed, (k, diff, allowed)


@pytest.mark.parametrize("march, estimator", MARCHES)
@pytest.mark.parametrize("storage", ["float", "triangle-id", "packed"])
def test_far_from_origin(storage, march, estimator):
    # catches: world-space float32 positions (rounding at 1e5 is 8e-3, the scene's detail)
    cmp = compare_renders(storage, shifts=SHIFTS, march=march, estimator=estimator)
    for shift, (covered, _, (diff, allowed)) in cmp.items():
        assert covered > 0.99, shift
        assert diff <= allowed, (shift, diff, allowed)


# ---------------------------------------------------------------- garbage storage
GARBAGE = np.array(
    [0x7FC00000, 0x7F800000, 0xFF800000, 0xFFFFFFFF, 0x7F7FFFFF, 0x00000001, 0x80000000, 0],
    np.uint32,
)


FILL = """
@group(0) @binding(0) var<storage, read> words: array<u32>;
@group(0) @binding(1) var dst: texture_storage_2d<{fmt}, write>;
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) g: vec3u) {{
    let size = textureDimensions(dst);
    if (g.x >= size.x || g.y >= size.y) {{ return; }}
    let i = (g.y * size.x + g.x) * {comps}u;
    {store}
}}
"""


def fill_texture(device, tex, data, name):
    """Write raw words into a storage-usable texture (the triangle storage has no COPY_DST)."""
    import wgpu

    fmt = {"tri_id": "r32uint", "tri_packed": "rgba32uint"}.get(name, "rgba32float")
    comps = 1 if name == "tri_id" else 4
    if fmt == "rgba32float":
        store = (
            "textureStore(dst, g.xy, bitcast<vec4f>(vec4u(words[i], words[i + 1u], "
            "words[i + 2u], words[i + 3u])));"
        )
    elif comps == 4:
        store = (
            "textureStore(dst, g.xy, vec4u(words[i], words[i + 1u], words[i + 2u], words[i + 3u]));"
        )
    else:
        store = "textureStore(dst, g.xy, vec4u(words[i], 0u, 0u, 0u));"
    code = FILL.format(fmt=fmt, comps=comps, store=store)
    pipe = device.create_compute_pipeline(
        layout="auto",
        compute={"module": device.create_shader_module(code=code), "entry_point": "main"},
    )
    buf = device.create_buffer_with_data(data=data.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    bg = device.create_bind_group(
        layout=pipe.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": buf, "offset": 0, "size": buf.size}},
            {"binding": 1, "resource": tex.create_view()},
        ],
    )
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    cp.dispatch_workgroups((data.shape[1] + 7) // 8, (data.shape[0] + 7) // 8, 1)
    cp.end()
    device.queue.submit([enc.finish()])


def garbage_storage_ao(storage, falloff="none"):
    """Render, overwrite the triangle storage with garbage words, re-run the AO pass alone:
    (passes re-run, pixels with NaN/Inf AO, pixels with AO outside [0, 1])."""
    c = S.floor_wall_case()
    s = Settings(
        width=64,
        height=48,
        storage=storage,
        samples=16,
        steps=32,
        radius=1.0,
        falloff=falloff,
        blur=False,
        guard_band=0,  # the storage overwritten below is the image's grid
    )
    r = Renderer(Scene.from_triangles(c.tris, c.cam), s)
    r.render(outputs=("ao", "surface"))
    rng = np.random.default_rng(0)
    w, h = 64, 48
    names = {
        "float": ["tri_v0", "tri_v1", "tri_v2"],
        "packed": ["tri_packed"],
        "triangle-id": ["tri_id"],
    }[storage]
    for name in names:
        tex = r.res.get(name)
        comps = 1 if name == "tri_id" else 4
        data = GARBAGE[rng.integers(0, len(GARBAGE), (h, w, comps))]
        if name == "tri_packed":
            data[..., 3] = rng.integers(1, 2**32, (h, w), dtype=np.uint64).astype(np.uint32)
        if name == "tri_id":
            data[..., 0] = np.where(
                rng.uniform(size=(h, w)) < 0.5,
                0xFFFFFFFF,
                rng.integers(len(c.tris) + 1, 2**31, (h, w)),
            )
        fill_texture(r.device, tex, data, name)
        back = r.read_texture(name).reshape(h, w, comps)
        np.testing.assert_array_equal(np.ascontiguousarray(back).view(np.uint32), data)
    res = r.render(settings=s.replace(seed=7), outputs=("ao", "surface"))
    ao = r.ao()
    bits = ao.view(np.uint32)
    with np.errstate(invalid="ignore"):
        outside = int((~((ao >= 0) & (ao <= 1))).sum())
    return res.passes, int(((bits & 0x7F800000) == 0x7F800000).sum()), outside


@pytest.mark.parametrize("storage", STORAGES)
def test_nan_inf_in_triangle_storage(storage):
    # guards finite AO in [0, 1]; no single naive variant tried makes it fail (no
    # ps_is_finite, negative-form MT, clamp trusted: docs/robustness.md, 'Not caught')
    passes, non_finite, outside = garbage_storage_ao(storage)
    assert "ao" in passes and "triangle" not in passes and "surface" not in passes
    assert non_finite == 0, "NaN/Inf in the AO"
    assert outside == 0
