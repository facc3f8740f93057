// SSAO pass (compute): normal-oriented hemisphere SSAO with a range check, the
// form of Crytek's SSAO (Mittring 2007, "Finding next gen: CryEngine 2") that
// orients the kernel around the normal (Chapman 2011, "SSAO Tutorial"; the
// "hemisphere SSAO" of LearnOpenGL). N points in the hemisphere of radius R; a
// point is occluded when the stored surface along its eye ray is in front of it;
// the range check fades occluders whose depth differs from the pixel's by more
// than R. Mapping: samples = kernel points; steps unused; radius = kernel radius.
// At its best: cosine-weighted kernel directions (so a plane through the point
// occludes exactly its cosine-weighted share, as A(x) counts), Chapman's
// lengths mix(0.1, 1, s^2) R (more points near the centre), and the depth of
// the stored surface taken on its triangle's plane, not at the texel centre.
//! include "lib_screen.wgsl"
//! include "lib_sequence.wgsl"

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
    let depth = nrm4.w;
    let fwd = ps_ss_forward();
    let basis = ps_onb(n);
    let r = ps_frame.radius;
    let bias = ps_origin_offset(p);
    let h = ps_ss_noise(gid.xy);
    let shift = ps_ss_shift(gid.xy);
    let jitter = ps_unit(ps_pcg(h ^ 0x85ebca6bu));
    let samples = max(ps_frame_counts.samples, 1u);
    var occlusion = 0.0;
    for (var i = 0u; i < samples; i++) {
        let w = basis * ps_cosine_hemisphere(ps_sequence(i, shift, 0u));
        let s = (f32(i) + jitter) / f32(samples);
        let q = p + w * (r * mix(0.1, 1.0, s * s));
        let px = ps_ss_project(q);
        if (!(px.z > ps_frame.near)) {
            continue;
        }
        let at = vec2i(floor(px.xy));
        if (!ps_in_bounds(at, size)) {
            continue;  // off screen: nothing is known, counted open
        }
        if (ps_ss_position(at).w == 0.0) {
            continue;  // background
        }
        let zs = ps_ss_surface_depth_along(q, at);
        let zq = dot(q, fwd);
        if (zs < zq - bias) {
            // Range check (Chapman 2011): smoothstep(0, 1, R / |z_p - z_s|).
            occlusion += smoothstep(0.0, 1.0, r / max(abs(depth - zs), 1e-30));
        }
    }
    textureStore(out_ao, px.out, vec4f(clamp(1.0 - occlusion / f32(samples), 0.0, 1.0)));
}
