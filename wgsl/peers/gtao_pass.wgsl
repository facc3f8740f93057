// GTAO pass (compute): ground-truth ambient occlusion of Jimenez, Wu, Pesce,
// Jarabo 2016 ("Practical Realtime Strategies for Accurate Indirect Occlusion",
// SIGGRAPH course; Activision tech report ATVI-TR-16-01), structured as
// XeGTAO's XeGTAO_MainPass (Intel, 2021): per slice (a screen direction phi,
// rotated per pixel) the view vector v and the slice direction span a plane;
// the normal projected into it has angle gamma from v and length |n_p|; the
// horizon cosines on both sides are the maxima of dot(normalize(S - P), v) over
// the samples S, starting at the tangent plane; the horizons are clamped to the
// hemisphere around n_p and the cosine-weighted visibility of the slice is
// integrated analytically:
//     a = |n_p| / 4 * sum_{h in h0, h1} (cos gamma + 2 h sin gamma - cos(2 h - gamma)).
// A = mean over slices: an estimate of the cosine-weighted A(x) of method.md
// wherever the depth buffer shows the occluders (it assumes them infinitely
// thick: a thin pole in front of a wall darkens the wall, the halo).
// Mapping: samples = slices; steps = samples per side of a slice (2 * steps taps
// per slice), placed at s^2 * projected radius (XeGTAO's sample distribution
// power 2), s = (k + jitter) / steps, at least 1.3 px from the centre;
// radius = R, a sample farther than R is ignored (falloff none) or weighted by
// the falloff, lerping its horizon cosine towards the tangent plane as XeGTAO's
// falloff does. Each sample is the point under its exact (sub-texel) screen
// position on the plane of the texel's stored triangle (ps_ss_surface_point),
// so the samples lie in the slice plane.
//! include "lib_screen.wgsl"

// cos(gamma + 2 delta) for |gamma| <= pi/2, |delta| <= pi/2, with every sin/cos
// argument inside [-pi, pi] (WGSL's accurate range).
fn cos_gamma_2delta(gamma: f32, delta: f32) -> f32 {
    return cos(gamma) * cos(2.0 * delta) - sin(gamma) * sin(2.0 * delta);
}

// XeGTAO's iarc term, with h = gamma + delta.
fn iarc(gamma: f32, delta: f32) -> f32 {
    let hh = gamma + delta;
    return (cos(gamma) + 2.0 * hh * sin(gamma) - cos_gamma_2delta(gamma, delta)) * 0.25;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let texel = px.texel;
    let pos4 = px.position;
    let p = pos4.xyz;
    let nrm4 = px.normal;
    let n = nrm4.xyz;
    let v = -normalize(p);  // towards the eye (the origin)
    let r = ps_frame.radius;
    let radius_px = r * ps_ss_pixels_per_unit(nrm4.w);
    let slices = max(ps_frame_counts.samples, 1u);
    let steps = max(ps_frame_counts.steps, 1u);
    let centre = vec2f(px.texel) + 0.5;  // gid: the AO grid
    let h = ps_ss_noise(gid.xy);
    let rot = ps_unit(ps_ss_shift(gid.xy).x);
    let min_px = min(1.3, radius_px);
    var visibility = 0.0;
    for (var sl = 0u; sl < slices; sl++) {
        let frame = ps_ss_slice(sl, slices, rot, v, n);
        let omega = frame.omega;
        let np_len = frame.np_len;
        if (!(np_len > 1e-6)) {
            visibility += 1.0;  // normal along the slice axis: the slice sees nothing
            continue;
        }
        let gamma = ps_ss_slice_gamma(frame, v);
        // tangent-plane horizons: angles gamma +- pi/2
        let low_pos = -sin(gamma);  // cos(gamma + pi/2)
        let low_neg = sin(gamma);  // cos(gamma - pi/2)
        var hc_pos = low_pos;
        var hc_neg = low_neg;
        let jitter = ps_unit(ps_pcg(h + sl * 0x68bc21ebu));
        for (var k = 0u; k < steps; k++) {
            let off = ps_ss_tap_offset(k, steps, jitter, radius_px, min_px);
            for (var side = 0u; side < 2u; side++) {
                let sgn = select(-1.0, 1.0, side == 0u);
                let tap = ps_ss_slice_tap(centre, omega, sgn, off, p);
                if (tap.w == 0.0) {
                    continue;
                }
                let delta = tap.xyz;
                let dist = length(delta);
                if (!(dist > 0.0)) {
                    continue;
                }
                let wgt = ps_hit_weight(dist, r);
                let shc = dot(delta / dist, v);
                if (side == 0u) {
                    hc_pos = max(hc_pos, mix(low_pos, shc, wgt));
                } else {
                    hc_neg = max(hc_neg, mix(low_neg, shc, wgt));
                }
            }
        }
        // horizon angles from v: + side positive, - side negative, clamped to the
        // hemisphere around the projected normal
        let d1 = min(acos(clamp(hc_pos, -1.0, 1.0)) - gamma, PS_PI * 0.5);
        let d0 = max(-acos(clamp(hc_neg, -1.0, 1.0)) - gamma, -PS_PI * 0.5);
        visibility += np_len * (iarc(gamma, d0) + iarc(gamma, d1));
    }
    textureStore(out_ao, px.out, vec4f(clamp(visibility / f32(slices), 0.0, 1.0)));
}
