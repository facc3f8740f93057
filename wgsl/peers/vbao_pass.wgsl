// VBAO pass (compute): GTAO with a visibility bitmask (Therrien, Levesque,
// Gilet 2023, "Screen Space Indirect Lighting with Visibility Bitmask").
// The slice set-up is GTAO's (gtao_pass.wgsl): per slice the view vector v and
// the slice direction e1 span a plane, the normal projected into it has angle
// gamma from v and length |n_p|. Where GTAO keeps one horizon per side (every
// occluder infinitely thick), VBAO splits the hemisphere around n_p, angles
// gamma - pi/2 .. gamma + pi/2 from v, into 32 equal sectors (one u32) and lets
// each sample occlude only the sectors between its front horizon, the angle of
// the sample S, and its back horizon, the angle of S moved away from the eye by
// the constant thickness T (along -v, which keeps it in the slice plane: the
// paper's "back = front + thickness"). Light passes behind a thin occluder, so
// the halo of GTAO around a pole in front of a wall goes away; a solid thicker
// than T lets light through behind its front surface (too open).
// Each unoccluded sector adds its cosine-weighted share, the integral of GTAO's
// slice integrand over it:
//     a = |n_p| * sum_{k unoccluded} G(theta_{k+1}) - G(theta_k),
//     G(t) = int_0^t cos(x - gamma) |sin x| dx = sign(t) * iarc(t),
// so with one contiguous horizon per side it is GTAO's slice integral exactly.
// A = sum of the slices' a / sum of their unoccluded a (a ratio estimator):
// GTAO's mean of a over slices reaches 1 on an open plane only on average over
// the slice rotation (|n_p| (cos gamma + gamma sin gamma) per slice), which the
// clamp to 1 turns into up to 3% false occlusion at grazing angles; the ratio is
// exactly 1 there and converges to the same A.
// A sector counts as occluded when its test point, at (k + u) / 32 of the
// hemisphere with u uniform per pixel and slice, lies in a sample's interval:
// unbiased over the noise, where the paper's floor/ceil rounding (any sector
// touched) over-occludes by up to a sector per interval and marks the sector at
// the tangent plane on every open plane through float rounding.
// Mapping as GTAO: samples = slices; steps = samples per side at s^2 * projected
// radius, at least 1.3 px; a sample farther than R is ignored (falloff none) or
// its two horizon cosines are lerped towards the tangent plane by the falloff
// weight, as GTAO lerps its horizon. Samples are exact G-buffer points on the
// stored triangle's plane (ps_ss_surface_point).
//! include "lib_screen.wgsl"
//! include "lib_bitmask.wgsl"
//!if LAYERS
//! include "lib_back.wgsl"

// With --layers 2 a sample's back horizon comes from the back layer where its
// texel holds a solid (lib_back.wgsl): the back plane where the eye ray through
// the sample leaves the solid, as a deep G-buffer gives screen-space AO its
// second layer (Mara, McGuire, Nowrouzezahrai, Luebke 2016, "Deep G-Buffers for
// Stable Global Illumination Approximation"; Bavoil and Sainz 2009, multi-layer
// SSAO). It replaces the constant-thickness point only where it lies farther
// behind the sample than T: T also stands in for the gaps between sparse
// samples, and a thinner real solid (the pole of `thin`) would let light through
// them (thin 4 x 16: MAE 0.0064 with T as the floor, 0.0073 without it).
// Arguments and result relative to the shading point p; `back_t` is the
// constant-thickness point.
fn vb_layer_back(at: vec2i, front: vec3f, p: vec3f, back_t: vec3f) -> vec3f {
    let bp = ps_back_point(at);
    if (bp.w == 0.0) {
        return back_t;  // no solid at the sample's texel (an open mesh, no back face)
    }
    let bn = ps_back_normal(at).xyz;
    let eye_ray = front + p;  // the sample, camera-relative: the eye is the origin
    let den = dot(bn, eye_ray);
    // the back plane along the eye ray at s times the sample's distance: s >= 1
    // (behind the sample), at most 1e4 (a grazing plane: in angle that is the
    // eye ray's own direction, GTAO's infinitely thick horizon), finite always
    var s = 1.0;
    if (abs(den) > 1e-20) {
        s = clamp(dot(bn, bp.xyz) / den, 1.0, 1e4);
    }
    if ((s - 1.0) * length(eye_ray) > ps_frame.thickness) {
        return eye_ray * s - p;
    }
    return back_t;
}
//!endif

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let texel = px.texel;
    let p = px.position.xyz;
    let nrm4 = px.normal;
    let n = nrm4.xyz;
    let v = -normalize(p);  // towards the eye (the origin)
    let r = ps_frame.radius;
    let thickness = ps_frame.thickness;
    let radius_px = r * ps_ss_pixels_per_unit(nrm4.w);
    let slices = max(ps_frame_counts.samples, 1u);
    let steps = max(ps_frame_counts.steps, 1u);
    let centre = vec2f(px.texel) + 0.5;  // gid: the AO grid
    let h = ps_ss_noise(gid.xy);
    let rot = ps_unit(ps_ss_shift(gid.xy).x);
    let min_px = min(1.3, radius_px);
    var visibility = 0.0;
    var full = 0.0;
    for (var sl = 0u; sl < slices; sl++) {
        let frame = ps_ss_slice(sl, slices, rot, v, n);
        let omega = frame.omega;
        let np_len = frame.np_len;
        if (!(np_len > 1e-6)) {
            continue;  // normal along the slice axis: the slice has no weight
        }
        let gamma = ps_ss_slice_gamma(frame, v);
        // horizon cosines of the tangent plane on each side: angles gamma +- pi/2
        let low_pos = -sin(gamma);
        let low_neg = sin(gamma);
        let lo_angle = gamma - 0.5 * PS_PI;  // sector 0 starts here
        let jitter = ps_unit(ps_pcg(h + sl * 0x68bc21ebu));
        let u = vb_sector_offset(h, sl);
        var occluded = 0u;
        for (var k = 0u; k < steps; k++) {
            let off = ps_ss_tap_offset(k, steps, jitter, radius_px, min_px);
            for (var side = 0u; side < 2u; side++) {
                let positive = side == 0u;
                let sgn = select(-1.0, 1.0, positive);
                let tap = ps_ss_slice_tap(centre, omega, sgn, off, p);
                if (tap.w == 0.0) {
                    continue;
                }
                let front = tap.xyz;
                let dist = length(front);
                let wgt = ps_hit_weight(dist, r);
                if (!(dist > 0.0) || !(wgt > 0.0)) {
                    continue;
                }
                var back = front - v * thickness;
//!if LAYERS
                back = vb_layer_back(vec2i(floor(centre + sgn * off * omega)), front, p, back);
//!endif
                let low = select(low_neg, low_pos, positive);
                let cf = mix(low, dot(front / dist, v), wgt);
                let cb = mix(low, dot(normalize(back), v), wgt);
                // signed angles from v: + side positive; the back horizon is
                // always farther from v than the front one
                let tf = sgn * acos(clamp(cf, -1.0, 1.0));
                let tb = sgn * acos(clamp(cb, -1.0, 1.0));
                let lo = (min(tf, tb) - lo_angle) / PS_PI;
                let hi = (max(tf, tb) - lo_angle) / PS_PI;
                occluded |= vb_sector_bits(lo, hi, u);
            }
        }
        let vis = vb_slice_visibility(occluded, gamma);
        visibility += np_len * vis.x;
        full += np_len * vis.y;
    }
    let a = select(1.0, visibility / full, full > 0.0);
    textureStore(out_ao, px.out, vec4f(clamp(a, 0.0, 1.0)));
}
