// Alchemy AO pass (compute): the Alchemy screen-space ambient obscurance of
// McGuire, Osman, Bukowski, Hennessy 2011 ("The Alchemy Screen-Space Ambient
// Obscurance Algorithm", HPG) in the form of its successor, Scalable Ambient
// Obscurance (McGuire, Mara, Luebke 2012, HPG; reference code SAO_AO.pix):
// N samples on a spiral over the screen-space disk of the projected radius R,
// each a stored surface point Q with v = Q - P contributing
//     max(R^2 - v.v, 0)^3 * max((v.n - beta) / (v.v + eps), 0),
// A = max(0, 1 - 5 sigma / (N R^5) * sum). SAO divides by R^6 and has sigma in
// world units; we take sigma in units of R (sigma = 1, SAO's default) so the
// result does not change when a scene and its radius are scaled together.
// Mapping: samples = spiral taps (SAO's golden-angle spiral, radius ~ (i + 0.5)/N
// so taps crowd near the centre); steps unused; radius = world radius R.
// beta = 1e-4 R + the renderer's self-offset: G-buffer points are exact here, so
// SAO's larger bias (meant for depth-reconstructed points) is not needed.
// The falloff setting is not used: the (R^2 - v.v)^3 weight is the method's own.
//! include "lib_screen.wgsl"

// Intensity sigma, in units of R (see AlchemyPass.SIGMA for the calibration).
override SAO_SIGMA: f32 = 1.0;
const GOLDEN_ANGLE: f32 = 2.39996322972865332;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let texel = px.texel;
    let pos4 = px.position;
    let size = ps_frame.size;
    let p = pos4.xyz;
    let nrm4 = px.normal;
    let n = nrm4.xyz;
    let r = ps_frame.radius;
    let r2 = r * r;
    let beta = 1.0e-4 * r + ps_origin_offset(p);
    let eps = 0.01 * r2;
    let disk_px = r * ps_ss_pixels_per_unit(nrm4.w);
    let centre = vec2f(px.texel) + 0.5;  // gid: the AO grid
    // Per-pixel rotation of the spiral in turns, kept in [0, 1) so the angle
    // below stays small enough for accurate sin/cos after reduction.
    let rot = ps_unit(ps_ss_shift(gid.xy).x);
    let samples = max(ps_frame_counts.samples, 1u);
    var sum = 0.0;
    for (var i = 0u; i < samples; i++) {
        let alpha = (f32(i) + 0.5) / f32(samples);
        // angle mod 2 pi, mapped into [-pi, pi] where WGSL's sin/cos are accurate
        let turns = fract(f32(i) * (GOLDEN_ANGLE / (2.0 * PS_PI)) + rot);
        let angle = (turns - 0.5) * 2.0 * PS_PI;
        let at = vec2i(floor(centre + disk_px * alpha * vec2f(cos(angle), sin(angle))));
        if (!ps_in_bounds(at, size)) {
            continue;
        }
        let q4 = ps_ss_position(at);
        if (q4.w == 0.0) {
            continue;
        }
        let v = q4.xyz - p;
        let vv = dot(v, v);
        let vn = dot(v, n);
        let f = max(r2 - vv, 0.0) / r2;  // (R^2 - v.v)^3 / R^6, in [0, 1]
        sum += f * f * f * max((vn - beta) / (vv + eps), 0.0);
    }
    // 5 sigma R / (N R^6) * sum_raw with sum_raw = R^6 * sum (f normalised above).
    let a = max(0.0, 1.0 - sum * r * (5.0 * SAO_SIGMA / f32(samples)));
    textureStore(out_ao, px.out, vec4f(a));
}
