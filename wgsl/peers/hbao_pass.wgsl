// HBAO pass (compute): horizon-based ambient occlusion of Bavoil, Sainz and
// Dimitrov 2008 ("Image-Space Horizon-Based Ambient Occlusion", SIGGRAPH talk
// and ShaderX7 6.2), with per-pixel normals for the tangent angle. For N_d
// screen directions (rotated per pixel) the G-buffer is marched N_s steps out to
// the projected radius; the horizon angle h rises over the tangent angle t, and
//     AO = 1/N_d sum_dirs sum_steps W(r) (sin h_k - sin h_{k-1}),  h_0 = t,
// the paper's per-sample attenuated form (angles are elevations over the view
// plane, view space: x right, y up, z towards the eye). A = 1 - AO.
// Mapping: samples = directions N_d; steps = steps N_s per direction (step
// length projected radius / (N_s + 1), jittered per direction); radius = R.
// W(r) follows the falloff setting (none: 1 inside R; the paper uses
// quadratic 1 - r^2/R^2). Angle bias 0: G-buffer points are exact here, so the
// paper's 30-degree bias against tessellation artifacts is not needed; each
// sample is the point under its exact (sub-texel) screen position, taken on the
// plane of the texel's stored triangle (lib_screen's ps_ss_surface_point).
// Known bias: the solid-angle measure (1/2 pi) cos(alpha) d alpha d theta is
// uniform, not cosine-weighted about the normal: on a ceiling at h = R/2 it
// gives about 1 - c, not 1 - c^2.
//! include "lib_screen.wgsl"

fn view_of(v: vec3f, right: vec3f, up: vec3f, fwd: vec3f) -> vec3f {
    return vec3f(dot(v, right), dot(v, up), -dot(v, fwd));
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let texel = px.texel;
    let pos4 = px.position;
    let size = ps_frame.size;
    let right = ps_ss_right();
    let up = ps_ss_up();
    let fwd = ps_ss_forward();
    let nrm4 = px.normal;
    let P = view_of(pos4.xyz, right, up, fwd);
    let N = view_of(nrm4.xyz, right, up, fwd);
    let r = ps_frame.radius;
    let radius_px = r * ps_ss_pixels_per_unit(nrm4.w);
    let dirs = max(ps_frame_counts.samples, 1u);
    let steps = max(ps_frame_counts.steps, 1u);
    if (radius_px < 1.0) {
        textureStore(out_ao, px.out, vec4f(1.0));  // the paper: radius under a pixel
        return;
    }
    let step_px = radius_px / f32(steps + 1u);
    let centre = vec2f(px.texel) + 0.5;  // gid: the AO grid
    let h = ps_ss_noise(gid.xy);
    let rot = ps_unit(ps_ss_shift(gid.xy).x);
    var ao = 0.0;
    for (var d = 0u; d < dirs; d++) {
        // angle in [-pi, pi): accurate sin/cos
        let turns = fract((f32(d) + rot) / f32(dirs));
        let theta = (turns - 0.5) * 2.0 * PS_PI;
        let dir_px = vec2f(cos(theta), sin(theta));  // pixel space, y down
        let dir_v = vec2f(dir_px.x, -dir_px.y);  // view space, y up
        // Tangent angle t: the tangent plane cut with the slice plane (the plane
        // through the eye that projects onto this screen direction), so samples
        // on the tangent plane have h = t exactly under perspective. The paper's
        // T = (dx, dy, -(N.x dx + N.y dy) / N.z) is that line for an orthographic
        // view; perspective would tilt it and grey open planes.
        let m = cross(P, vec3f(dir_v, 0.0));
        var T = cross(N, m);
        T = select(T, -T, dot(T.xy, dir_v) < 0.0);
        let txy = max(length(T.xy), 1e-12 * length(T));
        let tan_t = T.z / txy;
        var tan_prev = tan_t;
        var sin_prev = tan_t * inverseSqrt(1.0 + tan_t * tan_t);
        let jitter = ps_unit(ps_pcg(h + d * 0x68bc21ebu));
        for (var k = 0u; k < steps; k++) {
            let spx = centre + dir_px * (step_px * (f32(k) + jitter) + 1.0);
            let at = vec2i(floor(spx));
            if (!ps_in_bounds(at, size)) {
                break;
            }
            if (ps_ss_position(at).w == 0.0) {
                continue;
            }
            let D = view_of(ps_ss_surface_point(spx, at), right, up, fwd) - P;
            let dist = length(D);
            let lxy = length(D.xy);
            if (!(dist <= r) || !(lxy > 0.0)) {
                continue;
            }
            let tan_h = D.z / lxy;
            if (tan_h > tan_prev) {
                let sin_h = tan_h * inverseSqrt(1.0 + tan_h * tan_h);
                ao += ps_hit_weight(dist, r) * (sin_h - sin_prev);
                tan_prev = tan_h;
                sin_prev = sin_h;
            }
        }
    }
    textureStore(out_ao, px.out, vec4f(clamp(1.0 - ao / f32(dirs), 0.0, 1.0)));
}
