# ruff: noqa: E501  (WGSL one-liners of the naive variants)
"""Swap naive formulations into the renderer's WGSL and show the robustness checks failing.

Run: python tests/naive_variants.py  (output recorded in docs/robustness.md).
Each line: the check, the naive variant, what the check sees with it, and with
the shipped code. Not collected by pytest.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import gpu_harness as H
import numpy as np
import robust_scenes as S
import test_robust_camera_march as tc
import test_robust_e2e as te
import test_robust_frame as tf
import test_robust_intersect as ti
import test_robust_pack as tp
import test_robust_sampling as ts

import wgpu_psrao.shaders as shaders
from wgpu_psrao import packing
from wgpu_psrao.renderer import Renderer

MT = """
fn ps_intersect_triangle(o: vec3f, d: vec3f, p0: vec3f, p1: vec3f, p2: vec3f, t_max: f32) -> f32 {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if (abs(det) < EPS) { return -1.0; }
    let inv = 1.0 / det;
    let tv = o - p0;
    let u = dot(tv, pv) * inv;
    let qv = cross(tv, e1);
    let v = dot(d, qv) * inv;
    let t = dot(e2, qv) * inv;
    NEGATIVE_OR_POSITIVE
}
"""
POS = (
    "if (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 && t <= t_max) { return t; } return -1.0;"
)
NEG = "if (u < 0.0 || u > 1.0 || v < 0.0 || u + v > 1.0 || t <= 0.0 || t > t_max) { return -1.0; } return t;"


def mt(eps="1e-6", neg=False):
    code = MT.replace("EPS", eps).replace("NEGATIVE_OR_POSITIVE", NEG if neg else POS)
    return {"ps_intersect_triangle": code}


NO_DEGENERATE = {
    "ps_is_degenerate": "fn ps_is_degenerate(p0: vec3f, p1: vec3f, p2: vec3f) -> bool { return false; }"
}
FLOOR_DECODE = {
    "ps_quantize": """fn ps_quantize(x: f32, k: u32) -> u32 {
        return min(u32(floor(f32(ps_field_mask(k) + 1u) * clamp(x, 0.0, 1.0))), ps_field_mask(k)); }""",
    "ps_dequantize": "fn ps_dequantize(q: u32, k: u32) -> f32 { return f32(q) / exp2(f32(k)); }",
}
SCALE_ENCODE = {
    "ps_quantize": """fn ps_quantize(x: f32, k: u32) -> u32 {
        return u32(clamp(x, 0.0, 1.0) * exp2(f32(k))); }""",
    "ps_field_mask": "fn ps_field_mask(k: u32) -> u32 { return (1u << k) - 1u; }",
}
FRISVAD = {
    "ps_onb": """fn ps_onb(n: vec3f) -> mat3x3f {
    if (n.z < -0.9999999) { return mat3x3f(vec3f(0.0, -1.0, 0.0), vec3f(-1.0, 0.0, 0.0), n); }
    let a = 1.0 / (1.0 + n.z);
    let b = -n.x * n.y * a;
    return mat3x3f(vec3f(1.0 - n.x * n.x * a, b, -n.x), vec3f(b, 1.0 - n.y * n.y * a, -n.y), n); }"""
}
DUFF_SIGN = {
    "ps_onb": """fn ps_onb(n: vec3f) -> mat3x3f {
    let s = sign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    return mat3x3f(vec3f(1.0 + s * n.x * n.x * a, s * b, -s * n.x), vec3f(b, s + n.y * n.y * a, -n.y), n); }"""
}
UNIT_SCALE = {"ps_unit": "fn ps_unit(x: u32) -> f32 { return f32(x) * (1.0 / 4294967296.0); }"}
UNIFORM = {
    "ps_cosine_hemisphere": """fn ps_cosine_hemisphere(u: vec2f) -> vec3f {
    let z = u.x;
    let r = sqrt(max(0.0, 1.0 - z * z));
    let phi = 2.0 * PS_PI * u.y - PS_PI;
    return vec3f(r * cos(phi), r * sin(phi), z); }"""
}
FLOAT_R2 = {
    "ps_r2": """fn ps_r2(i: u32, shift: vec2u) -> vec2f {
    return fract(f32(i) * vec2f(0.7548776662, 0.5698402910) + vec2f(ps_unit(shift.x), ps_unit(shift.y))); }"""
}
CLIP_NEG = {
    "ps_clip_to_rect": """fn ps_clip_to_rect(a: vec2f, b: vec2f, size: vec2f) -> f32 {
    let d = b - a;
    var f = 1.0;
    if (d.x > 0.0) { f = min(f, (size.x - a.x) / d.x); }
    if (d.x < 0.0) { f = min(f, -a.x / d.x); }
    if (d.y > 0.0) { f = min(f, (size.y - a.y) / d.y); }
    if (d.y < 0.0) { f = min(f, -a.y / d.y); }
    if (f < 0.0 || f > 1.0) { return 0.0; }
    return f; }"""
}
BOUNDS_OFF = {
    "ps_in_bounds": """fn ps_in_bounds(texel: vec2i, size: vec2u) -> bool {
    return texel.x >= 0 && texel.y >= 0 && u32(texel.x) <= size.x && u32(texel.y) <= size.y; }"""
}
CAM_FLIP = {
    "ps_camera_dir": """fn ps_camera_dir(px: vec2f, size: vec2f, ray_x: vec3f, ray_y: vec3f, ray_z: vec3f) -> vec3f {
    let ndc = vec2f(px.x / size.x * 2.0 - 1.0, px.y / size.y * 2.0 - 1.0);
    return normalize(ndc.x * ray_x + ndc.y * ray_y + ray_z); }"""
}


def function_text(code: str, fn: str) -> str:
    """The shipped definition of WGSL function ``fn`` in ``code``."""
    marker = "\n// ---- cut ----\n"
    cut = H.replace_function(code, fn, marker)
    head = cut.index(marker)
    tail = len(cut) - head - len(marker)
    return code[head : len(code) - tail].strip()


def patched(lib: str, fn: str, *edits) -> dict:
    """{fn: the shipped text of ``fn`` (as compiled from ``lib``) with (old, new) edits}."""
    text = function_text(H.library_source(lib), fn)
    for old, new in edits:
        assert old in text, (fn, old)
        text = text.replace(old, new)
    return {fn: text}


@contextmanager
def renderer_wgsl(file: str, swap: dict | None = None, edits=()):
    """Make the renderer compile a naive ``file``: functions swapped, (old, new) text edits.

    wgpu_psrao.shaders.read_source (functools.cache'd) is wrapped for the duration;
    a Renderer created inside compiles the modified text (modules are cached per Renderer).
    """
    orig = shaders.read_source

    def naive(name):
        text = orig(name)
        if name == file:
            for fn, new in (swap or {}).items():
                text = H.replace_function(text, fn, new)
            for old, new in edits:
                assert old in text, (file, old)
                text = text.replace(old, new)
        return text

    shaders.read_source = naive
    try:
        yield
    finally:
        shaders.read_source = orig
        if hasattr(orig, "cache_clear"):
            orig.cache_clear()


@contextmanager
def patch_attr(obj, name, value):
    old = getattr(obj, name)
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


ONE_SIDED = patched(
    "lib_intersect.wgsl",
    "ps_intersect_triangle",
    (
        "let inside = (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0);",
        "let inside = e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0;",
    ),
)
UNSCALED_CROSS = patched(
    "lib_intersect.wgsl",
    "ps_scaled_cross",
    ("let a = e1 / m1;", "let a = e1;"),
    ("let b = e2 / m2;", "let b = e2;"),
)
PCG_MULT = patched("lib_sampling.wgsl", "ps_pcg", ("277803737u", "277803738u"))
FLOAT_SHIFT = {
    "ps_r2": """fn ps_r2(i: u32, shift: vec2u) -> vec2f {
    return fract(vec2f(ps_unit(i * PS_R2_A1), ps_unit(i * PS_R2_A2)) + vec2f(ps_unit(shift.x), ps_unit(shift.y))); }"""
}
CLAMP_SHIFT = {
    "ps_r2": """fn ps_r2(i: u32, shift: vec2u) -> vec2f {
    return min(vec2f(ps_unit(i * PS_R2_A1), ps_unit(i * PS_R2_A2)) + vec2f(ps_unit(shift.x), ps_unit(shift.y)), vec2f(0.99999994)); }"""
}
NO_MAX = patched(
    "lib_sampling.wgsl",
    "ps_cosine_hemisphere",
    ("sqrt(max(0.0, 1.0 - dot(d, d)))", "sqrt(1.0 - dot(d, d))"),
)
NO_ORIGIN_CASE = patched(
    "lib_sampling.wgsl",
    "ps_concentric_disk",
    ("if (a.x == 0.0 && a.y == 0.0) {\n        return vec2f(0.0);\n    }", ""),
)
SHIRLEY_CHIU_97 = {
    "ps_concentric_disk": """fn ps_concentric_disk(u: vec2f) -> vec2f {
    let a = 2.0 * u - vec2f(1.0);
    var r = 0.0;
    var phi = 0.0;
    if (a.x > -a.y) {
        if (a.x > a.y) { r = a.x; phi = (PS_PI / 4.0) * (a.y / a.x); }
        else { r = a.y; phi = (PS_PI / 4.0) * (2.0 - a.x / a.y); }
    } else {
        if (a.x < a.y) { r = -a.x; phi = (PS_PI / 4.0) * (4.0 + a.y / a.x); }
        else { r = -a.y; if (a.y != 0.0) { phi = (PS_PI / 4.0) * (6.0 - a.x / a.y); } }
    }
    return r * vec2f(cos(phi), sin(phi)); }"""
}
PIX_HALF = patched(
    "lib_camera.wgsl",
    "ps_clip_to_pixel",
    (
        "(ndc.x * 0.5 + 0.5) * size.x, (0.5 - ndc.y * 0.5) * size.y",
        "(ndc.x * 0.5 + 0.5) * size.x - 0.5, (0.5 - ndc.y * 0.5) * size.y - 0.5",
    ),
)
PIX_Y_UP = patched(
    "lib_camera.wgsl",
    "ps_clip_to_pixel",
    ("(0.5 - ndc.y * 0.5) * size.y", "(ndc.y * 0.5 + 0.5) * size.y"),
)
# triangle_pass.wgsl, packed: each triangle quantized in its own bounding box
OWN_BOX = [
    (
        "    let lo = ps_frame.box_min.xyz;\n    let inv = ps_frame.box_inv_extent.xyz;",
        "    let lo = min(tri.v0, min(tri.v1, tri.v2));\n"
        "    let inv = 1.0 / max(max(tri.v0, max(tri.v1, tri.v2)) - lo, vec3f(1e-30));",
    )
]
# ao_pass.wgsl: the origin offset along the ray instead of along the normal
ALONG_RAY = [
    ("let o = p + n * ps_origin_offset(p);", "let o = p;"),
    (
        "ps_intersect_triangle(o, w, tri.v0, tri.v1, tri.v2, r)",
        "ps_intersect_triangle(o + w * ps_origin_offset(p), w, tri.v0, tri.v1, tri.v2, r)",
    ),
]
# ao_pass.wgsl: no normal offset, hits accepted beyond a fixed t-epsilon
T_EPSILON = [
    ("let o = p + n * ps_origin_offset(p);", "let o = p;"),
    ("if (t > 0.0) {\n                occlusion", "if (t > 1e-4) {\n                occlusion"),
]
COS_TWICE = [
    ("occlusion += ps_hit_weight(t, r);", "occlusion += 1.5 * ps_hit_weight(t, r) * dot(w, n);")
]
NO_FINITE = {"ps_is_finite": "fn ps_is_finite(x: f32) -> bool { return true; }"}


def run_property_test(test, swap=None):
    """Run a hypothesis test (all its examples) with ``swap`` in every harness shader:
    'passes', or 'fails' and hypothesis' falsifying example."""
    import contextlib
    import io

    shipped_run_lib = H.run_lib

    def run_lib(*args, swap=None, **kw):
        return shipped_run_lib(*args, swap=naive, **kw)

    naive = swap
    out = io.StringIO()
    with patch_attr(H, "run_lib", run_lib), contextlib.redirect_stdout(out):
        try:
            test()
        except AssertionError as e:
            notes = [*getattr(e, "__notes__", []), *out.getvalue().splitlines()]
            example = " ".join(x.split("#")[0].strip() for x in notes if x.split("#")[0].strip())
            return f"hypothesis run fails: {example[:200]}"
    return "hypothesis run passes"


def quantize_float64(x, k):
    """packing.quantize rounding in float64 (the naive mirror)."""
    x = np.asarray(x, dtype=np.float32).astype(np.float64)
    mask = packing.field_mask(k)
    xc = np.where(np.isnan(x), 0.0, np.clip(x, 0.0, 1.0))
    q = np.minimum(np.floor(0.5 + mask * xc), mask)
    return np.where(xc >= 1, mask, q).astype(np.uint32)


def _world_packing_frame(self):
    """Renderer.packing_frame without subtracting the eye."""
    lo, hi = self._bounds
    span = hi - lo
    span = np.maximum(span, max(span.max(), 1e-30) * 1e-6)
    lo32 = np.nextafter(lo.astype(np.float32), np.float32(-np.inf))
    ext32 = np.nextafter((span * (1 + 1e-6)).astype(np.float32), np.float32(np.inf))
    return lo32, ext32


def _world_upload(self):
    world = self._positions64.astype(np.float32)
    self.device.queue.write_buffer(self.res.get("positions"), 0, world.tobytes())


_shipped_frame_params = Renderer.frame_params


def _world_frame_params(self, settings):
    u = _shipped_frame_params(self, settings)
    cam = self.camera
    near, far = self.clip_planes()
    proj = cam.projection(settings.width / settings.height, near, far)
    u["view_proj"] = (proj @ cam.view_matrix()).T.astype(np.float32)  # eye in the matrix
    eye = np.asarray(cam.eye, np.float32)
    u["ray_x"][3], u["ray_y"][3], u["ray_z"][3] = eye  # the unused w's carry the eye
    return u


# surface_pass.wgsl: camera rays start at the (float32) eye, points are world-space
WORLD_SURFACE = [
    (
        "let texel = vec2i(gid.xy);",
        "let texel = vec2i(gid.xy);\n    let eye = vec3f(ps_frame.ray_x.w, ps_frame.ray_y.w, ps_frame.ray_z.w);",
    ),
    ("ps_intersect_plane(vec3f(0.0), d,", "ps_intersect_plane(eye, d,"),
    ("position = vec4f(d * t, 1.0);", "position = vec4f(eye + d * t, 1.0);"),
]


@contextmanager
def world_space():
    """Naive: world-space float32 positions, the eye in the view matrix (no camera-relative
    float64 subtraction); every pass then works on world coordinates."""
    with (
        patch_attr(Renderer, "_upload_positions", _world_upload),
        patch_attr(Renderer, "packing_frame", _world_packing_frame),
        patch_attr(Renderer, "frame_params", _world_frame_params),
        renderer_wgsl("surface_pass.wgsl", edits=WORLD_SURFACE),
    ):
        yield


def row(check, variant, naive, shipped):
    print(f"| {check} | {variant} | {naive} | {shipped} |")


def harness_rows():
    _t, bad = ti.check_parallel(mt("0.0", neg=True))
    row(
        "test_parallel_and_coplanar_rays_miss",
        "Moller-Trumbore, negative-form accept",
        f"{bad.size} of 6 det=0 rays hit",
        f"{ti.check_parallel()[1].size} hit",
    )
    exps = [-4, -3, -2, 0]
    row(
        "test_tiny_triangles_hit_without_det_epsilon",
        "MT with abs(det) < 1e-6",
        f"misses {ti.check_tiny(exps, mt())}",
        f"misses {ti.check_tiny(exps)}",
    )
    for off in ti.OFFSETS[:2]:
        a = ti.diagonal_rays(off)
        row(
            f"test_watertight_shared_edge[{off}]",
            "textbook MT (eps 0, positive form)",
            f"{ti.leaks(*a, swap=mt('0.0'))} of 20000 leak",
            f"{ti.leaks(*a)} leak",
        )
        f = ti.fan_rays(off)
        row(
            f"test_watertight_vertex_fan[{off}]",
            "textbook MT",
            f"{ti.fan_leaks(*f, swap=mt('0.0'))} of 8192 leak",
            f"{ti.fan_leaks(*f)} leak",
        )
    row(
        "test_degenerate_and_empty_triangles_never_hit",
        "watertight test without ps_is_degenerate",
        f"{ti.check_degenerate(NO_DEGENERATE)}",
        f"{ti.check_degenerate()}",
    )
    row(
        "test_quantize_endpoints_every_bit_width",
        "u32(x * 2^k), mask (1 << k) - 1",
        f"{len(tp.check_endpoints(SCALE_ENCODE))} of 32 widths wrong",
        f"{len(tp.check_endpoints())} wrong",
    )
    err, step, _sigma = tp.round_trip_bias(10, swap=FLOOR_DECODE)
    err2, _, _ = tp.round_trip_bias(10)
    row(
        "test_round_trip_error_and_bias[10]",
        "floor encode, q / 2^k decode",
        f"mean error {err.mean() / step:+.3f} step",
        f"{err2.mean() / step:+.4f} step",
    )
    e_f = tf.frame_error(tf.KNOWN, FRISVAD)
    e_s = tf.frame_error(tf.KNOWN, DUFF_SIGN)
    row(
        "test_frame_at_poles_and_known_bad_vectors",
        "Frisvad 2012",
        f"max error {np.nanmax(e_f):.2e}",
        f"{tf.frame_error(tf.KNOWN).max():.2e}",
    )
    row(
        "test_frame_at_poles_and_known_bad_vectors",
        "Duff with sign(n.z)",
        f"max error {np.max(np.where(np.isfinite(e_s), e_s, np.inf)):.2e}",
        "as above",
    )
    u = ts.H.sampling(ts.EDGE_U32, ts.EDGE_U32, swap=UNIT_SCALE)["unit"]
    row(
        "test_unit_interval_endpoints",
        "x * 2^-32",
        f"unit(0xFFFFFFFF) = {u.max()!r}",
        f"{ts.H.sampling(ts.EDGE_U32, ts.EDGE_U32)['unit'].max()!r}",
    )
    row(
        "test_r2_keeps_resolution_at_large_indices",
        "float fract(n * alpha)",
        f"{ts.r2_distinct(swap=FLOAT_R2)[0]} of 4096 distinct",
        f"{ts.r2_distinct()[0]} distinct",
    )
    stat, dof = ts.chi_square(swap=UNIFORM)
    row(
        "test_cosine_distribution_chi_square",
        "uniform hemisphere",
        f"chi2 {stat:.0f} (dof {dof}, limit {ts.ref.chi_square_threshold(dof, 1e-6):.0f})",
        f"{ts.chi_square()[0]:.0f}",
    )
    row(
        "test_march_clip_stays_on_screen",
        "negative-form range check, no finiteness test",
        f"{tc.check_clip(CLIP_NEG)}",
        f"{tc.check_clip()}",
    )
    got, want = tc.check_in_bounds(BOUNDS_OFF)
    row("test_in_bounds_edges", "u32(x) <= size", f"{int((got != want).sum())} wrong", "0")
    px = np.array([[0.5, 0.5]])
    d, _ = tc.H.camera_dir(px, (4, 4), [1, 0, 0], [0, 1, 0], [0, 0, -1], swap=CAM_FLIP)
    row(
        "test_camera_dir_matches_float64",
        "ndc.y not flipped",
        f"top-left pixel ray {np.round(d[0], 3).tolist()}",
        "[-0.6, 0.6, -0.529] expected",
    )


def fmt(d: dict) -> str:
    return ", ".join(f"{k}: {v}" for k, v in d.items())


def intersect_rows():
    args = [(2.0, 0.0, 0.5, 11), (-3.0, 1.0, 0.0, 12), (5.0, -4.0, 1.5, 13)]
    for a in args:
        row(
            f"test_matches_float64_reference{a}",
            "one-sided watertight test (inside: all edge functions >= 0)",
            fmt(ti.check_float64_reference(*a, swap=ONE_SIDED)),
            fmt(ti.check_float64_reference(*a)),
        )
    row(
        "test_matches_float64_reference (all 25 examples)",
        "one-sided watertight test",
        run_property_test(ti.test_matches_float64_reference, ONE_SIDED),
        run_property_test(ti.test_matches_float64_reference),
    )
    for eps in ("1e-6", "0.0"):
        row(
            "test_nan_inf_vertices_never_hit",
            f"MT, negative-form accept (reject if u < 0 || u > 1 ...), abs(det) < {eps}",
            fmt(ti.check_nan_inf(mt(eps, neg=True))),
            fmt(ti.check_nan_inf()),
        )
    row(
        "test_triangle_normal_tiny_huge_degenerate",
        "unscaled cross product (no division by the largest component)",
        fmt(ti.check_triangle_normal(UNSCALED_CROSS)),
        fmt(ti.check_triangle_normal()),
    )


def pack_rows():
    for a in [((11, 11, 10), 1.0, 1.0, 21), ((8, 8, 8), -2.0, 3.0, 22), ((1, 1, 30), 0.0, 0.0, 23)]:
        with patch_attr(packing, "quantize", quantize_float64):
            naive = tp.check_pack_mirror(*a)
        row(
            f"test_pack_matches_numpy_mirror{a}",
            "numpy mirror rounding in float64",
            fmt(naive),
            fmt(tp.check_pack_mirror(*a)),
        )
    with patch_attr(packing, "quantize", quantize_float64):
        naive = run_property_test(tp.test_pack_matches_numpy_mirror)
    row(
        "test_pack_matches_numpy_mirror (all 25 examples)",
        "numpy mirror rounding in float64",
        naive,
        run_property_test(tp.test_pack_matches_numpy_mirror),
    )
    for bits in [(11, 11, 10), (3, 3, 3)]:
        with renderer_wgsl("triangle_pass.wgsl", edits=OWN_BOX):
            naive = tp.check_shared_vertex(bits)
        row(
            f"test_shared_vertex_packs_bit_identically[{bits}]",
            "each triangle quantized in its own bounding box",
            fmt(naive),
            fmt(tp.check_shared_vertex(bits)),
        )


def frame_sampling_camera_rows():
    for a in [(-4.0, 5, True), (-2.5, 6, True), (-6.0, 7, True), (-4.0, 8, False)]:
        row(
            f"test_frame_near_poles{a}",
            "Frisvad 2012",
            f"max error {tf.near_pole_errors(*a, swap=FRISVAD).max():.2e} (TOL {tf.TOL:.2e})",
            f"{tf.near_pole_errors(*a).max():.2e}",
        )
    row(
        "test_frame_near_poles (all 25 examples)",
        "Frisvad 2012",
        run_property_test(tf.test_frame_near_poles, FRISVAD),
        run_property_test(tf.test_frame_near_poles),
    )
    for name, swap in (
        ("PCG multiplier 277803738 (not 277803737)", PCG_MULT),
        ("float R2 fract(n * alpha)", FLOAT_R2),
    ):
        row(
            "test_pcg_hash_r2_are_bit_exact",
            name,
            fmt(ts.check_bit_exact(swap)),
            fmt(ts.check_bit_exact()),
        )
    lim = ts.ref.chi_square_threshold
    d0, s0, dof = ts.r2_chi_square()
    for name, swap in (
        ("shift added as a float, then fract", FLOAT_SHIFT),
        ("shift added as a float, clamped (not wrapped)", CLAMP_SHIFT),
    ):
        d, st, dof = ts.r2_chi_square(swap)
        row(
            "test_r2_directions_chi_square_as_the_ao_pass_uses_them",
            name,
            f"{d} of {1 << 18} points differ; chi2 {st:.0f} (dof {dof}, limit {lim(dof, 1e-6):.0f})",
            f"{d0} differ; chi2 {s0:.0f}",
        )
    for name, swap in (
        ("sqrt(1 - |d|^2) without max(0, ...)", NO_MAX),
        ("concentric map without its a = (0, 0) case", NO_ORIGIN_CASE),
        ("Shirley-Chiu 1997 map (phi up to 7 pi / 4)", SHIRLEY_CHIU_97),
        ("both of the above", {**NO_MAX, **SHIRLEY_CHIU_97}),
        ("no max(0, ...) and unit = x * 2^-32 (u = 1 overshoots)", {**NO_MAX, **UNIT_SCALE}),
    ):
        row(
            "test_cosine_hemisphere_at_edge_inputs",
            name,
            fmt(ts.check_hemisphere_edges(swap)),
            fmt(ts.check_hemisphere_edges()),
        )
    for name, swap in (
        ("pixel centres at integers (- 0.5)", PIX_HALF),
        ("y not flipped", PIX_Y_UP),
    ):
        got, want = tc.check_to_pixel(swap)
        row(
            "test_to_pixel_conventions",
            name,
            f"{got.tolist()}",
            f"{tc.check_to_pixel()[0].tolist()} (want {want.tolist()})",
        )


def case_result(got):
    lo, hi = got["range"]
    return f"O = {got['measured']:.4f}, allowed [{lo:.4f}, {hi:.4f}], {got['pixels']} px"


def e2e_rows(storages=("float", "triangle-id", "packed")):
    wall = S.floor_wall_case()
    for name, ctx in (
        ("uniform hemisphere directions", lambda: renderer_wgsl("lib_sampling.wgsl", UNIFORM)),
        (
            "cosine applied twice (hit weight 1.5 cos)",
            lambda: renderer_wgsl("ao_pass.wgsl", edits=COS_TWICE),
        ),
    ):
        for st in storages[:1]:
            with ctx():
                naive = te.check_case(wall, st)
            row(
                f"test_floor_beside_wall[{st}]",
                name,
                case_result(naive),
                case_result(te.check_case(wall, st)),
            )
    for st in storages:
        g = S.groove_case(90)
        with renderer_wgsl("ao_pass.wgsl", edits=ALONG_RAY):
            naive = te.check_case(g, st)
        row(
            f"test_v_groove[90-{st}]",
            "origin offset along the ray, not the normal",
            case_result(naive),
            case_result(te.check_case(g, st)),
        )
    for mode in te.PLANE_MODES:
        with renderer_wgsl("ao_pass.wgsl", edits=T_EPSILON):
            naive = te.lone_plane_occlusion(*mode)
        bad = {k: v[1] for k, v in naive.items() if v[1]}
        ok = {k: v[1] for k, v in te.lone_plane_occlusion(*mode).items() if v[1]}
        row(
            f"test_lone_plane_zero_occlusion[{mode}]",
            "no normal offset, hits at t > 1e-4",
            f"occluded px per (D, elev): {bad}",
            f"{ok or 0}",
        )


def show_compare(res):
    return "; ".join(
        f"{k}: cover {c:.3f}, identical {i}, diff {d:.4f} (allowed {a:.4f})"
        for k, (c, i, (d, a)) in res.items()
    )


def e2e_invariance_rows(storages=("float", "triangle-id", "packed")):
    for st in ("float", "packed"):
        with patch_attr(Renderer, "self_offset", lambda self, settings: 1e-3):
            naive = te.compare_renders(st, scales=te.SCALES)
        row(
            f"test_scale_invariance[{st}]",
            "self offset fixed at 1e-3 world units",
            show_compare(naive),
            show_compare(te.compare_renders(st, scales=te.SCALES)),
        )
    for st in storages:
        with world_space():
            naive = te.compare_renders(st, shifts=te.SHIFTS)
        row(
            f"test_far_from_origin[{st}]",
            "world-space float32 positions, eye in the view matrix",
            show_compare(naive),
            show_compare(te.compare_renders(st, shifts=te.SHIFTS)),
        )
    for st in storages:
        for name, ctx in (
            (
                "no ps_is_finite checks (always true)",
                lambda: renderer_wgsl("lib_math.wgsl", NO_FINITE),
            ),
            (
                "MT, negative-form accept, no det test",
                lambda: renderer_wgsl("lib_intersect.wgsl", mt("0.0", neg=True)),
            ),
        ):
            with ctx():
                _, nonfinite, outside = te.garbage_storage_ao(st)
            _, n2, o2 = te.garbage_storage_ao(st)
            row(
                f"test_nan_inf_in_triangle_storage[{st}]",
                name,
                f"non-finite AO px {nonfinite}, outside [0, 1] {outside}",
                f"{n2}, {o2}",
            )


NAN_CHAIN = [
    ("lib_intersect.wgsl", {"swap": mt("0.0", neg=True)}),
    (
        "ao_pass.wgsl",
        {
            "edits": [
                (
                    "if (t > 0.0) {\n                occlusion",
                    "if (t != -1.0) {\n                occlusion",
                )
            ]
        },
    ),
    ("lib_ao.wgsl", {"edits": [("if (!(t <= r)) {", "if (t > r) {")]}),
]


def extra_rows():
    for st, name, ctx in (
        (
            "float",
            "uniform hemisphere directions",
            lambda: renderer_wgsl("lib_sampling.wgsl", UNIFORM),
        ),
        (
            "packed",
            "no normal offset, hits at t > 1e-4",
            lambda: renderer_wgsl("ao_pass.wgsl", edits=T_EPSILON),
        ),
    ):
        g = S.groove_case(90)
        with ctx():
            naive = te.check_case(g, st)
        row(f"test_v_groove[90-{st}]", name, case_result(naive), case_result(te.check_case(g, st)))
    from contextlib import ExitStack

    for falloff in ("none", "linear"):
        with ExitStack() as stack:
            for file, kw in NAN_CHAIN:
                stack.enter_context(renderer_wgsl(file, **kw))
            _, nonfinite, outside = te.garbage_storage_ao("float", falloff)
        _, n2, o2 = te.garbage_storage_ao("float", falloff)
        row(
            f"test_nan_inf_in_triangle_storage[float-{falloff}]",
            "MT negative form + hit if t != -1 + weight guard if (t > r) (clamp trusted)",
            f"non-finite AO px {nonfinite}, outside [0, 1] {outside}",
            f"{n2}, {o2}",
        )


SECTIONS = {
    "harness": harness_rows,
    "intersect": intersect_rows,
    "pack": pack_rows,
    "fsc": frame_sampling_camera_rows,
    "e2e": e2e_rows,
    "invariance": e2e_invariance_rows,
    "extra": extra_rows,
}


def main(names=()):
    print("| check (test) | naive variant | naive result | shipped result |")
    print("|---|---|---|---|")
    for name in names or SECTIONS:
        SECTIONS[name]()


if __name__ == "__main__":
    main(sys.argv[1:])
