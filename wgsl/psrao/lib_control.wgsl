// The depth buffer's horizon as a control variate of psrao's exact directions
// (--control-taps K; Kalos and Whitlock, "Monte Carlo Methods", ch. 4, control
// variates). A direction w drawn cosine-weighted around n lies in the half-slice
// through the eye and w; that half-slice is theta in [a, b] (from the view vector
// v towards w's side, the part inside the hemisphere) and the cosine density
// there is f(theta) = |n_p| cos(theta - gamma) sin(theta) (GTAO's decomposition,
// Jimenez, Wu, Pesce, Jarabo 2016). K taps of the depth buffer along the
// half-slice's screen line give a horizon theta_h, and with it the model's
// occlusion O_h(theta) = [theta >= theta_h] and its mean over the half-slice in
// closed form, G / F (G: f's integral over [theta_h, b], F: over [a, b]). A
// direction is drawn in a half-slice with probability F / pi, so G / F has the
// mean of O_h over the hemisphere, and
//     O(w) - O_h(w) + G / F
// has the mean of the exact march's O(w), whatever the horizon is: the taps depend
// on the half-slice, never on w's angle in it. Where the depth buffer predicts the
// march (open floors, the sides of solids) only the smooth G / F remains: GTAO's
// noise instead of a hit-or-miss one. Where it does not (thin occluders, hidden
// geometry, off-screen) the difference term corrects it, at the directions'
// noise.
//! include "lib_screen.wgsl"

// Integral of cos(theta - gamma) sin(theta) from 0 to theta (theta >= 0):
// -cos(2 theta - gamma) / 4 + theta sin(gamma) / 2 + cos(gamma) / 4, the double
// angle through products so that no argument leaves [-pi, pi].
fn ps_half_slice_mass(theta: f32, gamma: f32) -> f32 {
    let c = cos(theta);
    let sn = sin(theta);
    let cg = cos(gamma);
    let sg = sin(gamma);
    let c2g = (2.0 * c * c - 1.0) * cg + 2.0 * sn * c * sg;  // cos(2 theta - gamma)
    return (cg - c2g) * 0.25 + 0.5 * theta * sg;
}

// One half-slice: from v towards the unit tangent t (perpendicular to v), the
// angles theta in [a, b] inside the hemisphere. Returns (G, F, theta_h): f's
// integral below the horizon and over [a, b] (without |n_p|, which both share)
// and the horizon angle (b where nothing is above the hemisphere's edge).
fn ps_half_slice(o: vec3f, v: vec3f, t: vec3f, n: vec3f, s0: vec2f, radius_px: f32, r: f32, taps: u32, jitter: f32) -> vec3f {
    let gamma = atan2(dot(n, t), dot(n, v));  // in [-pi, pi]
    let a = max(gamma - 0.5 * PS_PI, 0.0);
    let b = min(gamma + 0.5 * PS_PI, PS_PI);
    if (!(b > a)) {
        return vec3f(0.0, 0.0, b);
    }
    let m_b = ps_half_slice_mass(b, gamma);
    let f_mass = m_b - ps_half_slice_mass(a, gamma);
    // the half-slice's screen direction: where a point moved from o along t projects
    let fsize = vec2f(ps_frame.size);
    let tip = ps_clip_to_pixel(ps_frame.view_proj * vec4f(o + t * (1e-2 * length(o)), 1.0), fsize);
    let dir = tip - s0;
    let dir_len = length(dir);
    // The horizon cosine, from the hemisphere's edge (GTAO's tangent-plane start).
    let low = cos(b);
    var hc = low;
    if (dir_len > 0.0 && ps_is_finite(dir_len)) {
        let omega = dir / dir_len;
        let min_px = min(1.3, radius_px);
        for (var k = 0u; k < taps; k++) {
            let off = ps_ss_tap_offset(k, taps, jitter, radius_px, min_px);
            let tap = ps_ss_slice_tap(s0, omega, 1.0, off, o);
            if (tap.w == 0.0) {
                continue;  // off screen or background
            }
            let delta = tap.xyz;
            let dist = length(delta);
            if (!(dist > 0.0) || !(dot(delta, t) > 0.0)) {
                continue;  // not on this side of v
            }
            hc = max(hc, mix(low, dot(delta / dist, v), ps_hit_weight(dist, r)));
        }
    }
    let theta_h = max(acos(clamp(hc, -1.0, 1.0)), a);
    var g = 0.0;
    if (theta_h < b) {
        g = m_b - ps_half_slice_mass(theta_h, gamma);
    }
    return vec3f(g, f_mass, theta_h);
}

// G / F - O_h(w) for the direction w from o (the offset origin; s0 its pixel,
// depth the pixel's linear view depth, r the AO radius): add it to the
// direction's occlusion. 0 where the half-slice is degenerate (w along v, or no
// hemisphere in it): there the direction stands alone, which changes the mean
// only on a set of directions of measure zero.
fn ps_horizon_control(o: vec3f, n: vec3f, w: vec3f, s0: vec2f, depth: f32, r: f32, taps: u32, jitter: f32) -> f32 {
    let v = normalize(-o);
    let tw = w - dot(w, v) * v;
    let tw_len = length(tw);
    if (!(tw_len > 1e-6)) {
        return 0.0;
    }
    let t = tw / tw_len;
    let theta_w = atan2(tw_len, dot(w, v));  // in [0, pi]
    let radius_px = r * ps_ss_pixels_per_unit(depth);
    let side = ps_half_slice(o, v, t, n, s0, radius_px, r, taps, jitter);
    if (!(side.y > 1e-7)) {
        return 0.0;
    }
    return side.x / side.y - select(0.0, 1.0, theta_w >= side.z && side.z < PS_PI);
}
