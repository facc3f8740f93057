# ruff: noqa: E501  (WGSL one-liners of the naive variants)
"""Swap naive formulations into the renderer's WGSL and show the robustness checks failing.

Run: python tests/naive_variants.py  (output recorded in docs/robustness.md).
Each line: the check, the naive variant, what the check sees with it, and with
the shipped code. Not collected by pytest.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import numpy as np
import test_robust_camera_march as tc
import test_robust_frame as tf
import test_robust_intersect as ti
import test_robust_pack as tp
import test_robust_sampling as ts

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


def row(check, variant, naive, shipped):
    print(f"| {check} | {variant} | {naive} | {shipped} |")


def main():
    print("| check (test) | naive variant | naive result | shipped result |")
    print("|---|---|---|---|")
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


if __name__ == "__main__":
    main()
