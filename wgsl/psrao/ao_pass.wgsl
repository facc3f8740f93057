// AO pass (compute): the method of the thesis (chapter 3.2.2). For each pixel,
// N cosine-weighted directions around the geometric normal, rotated per pixel by
// seeded noise; each direction is marched in screen space for S steps out to the
// radius R; at each step the stored triangle is fetched and intersected exactly.
// The first hit within R occludes the direction. With falloff "none" the result
// estimates A(x) = 1 - (1/pi) * integral V_R(x, w) (n . w) dw (method.md).
// With ADAPTIVE (--adaptive) a pixel marches its directions after the first only
// where another pixel of its 16x16 workgroup found its first one occluded: an
// open tile's pixels keep their first alone (docs/march.md, "Directions where
// they are needed").
//! include "lib_ao.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_march.wgsl"
//! include "lib_sampling.wgsl"
//! include "lib_sequence.wgsl"
//! include "storage_{STORAGE}.wgsl"
//!if LAYERS
//! include "lib_layers.wgsl"
//!endif

// The occlusion weight of direction j of the pixel's sequence (0: open): march the
// segment o -> o + R w for S steps, testing the triangle stored at each.
fn ps_march_direction(ray: PsAoRay, j: u32) -> f32 {
    let o = ray.o;
    let clip_o = ray.clip_o;
    let s0 = ray.s0;
    let own_id = ray.own_id;
    let size = ps_frame.size;
    let fsize = vec2f(size);
    let r = ps_frame.radius;
    let w = ray.basis * ps_cosine_hemisphere(ps_sequence(j, ray.shift, ray.start));
    // March segment o -> o + R w, clipped to the near plane (lib_march.wgsl), then
    // the screen segment to the viewport: steps outside it would read nothing,
    // so all S steps go to the part that can hit stored triangles.
    let end = ps_march_end(o, w, r, clip_o, s0, fsize);
    let s1 = s0 + (end.se - s0) * end.g;
    // Never more steps than texels on the segment: extra ones would refetch.
    let len_px = length(s1 - s0);
    let n_steps = min(ray.steps, u32(ceil(len_px)) + 1u);
    let jitter = ps_unit(ps_pcg(ray.h + j * 0x68bc21ebu));
    var last_id = own_id;
//!if PEEL
    var last_peel = own_id;
//!endif
    // With two layers this is a while-while loop (as the hierarchical march,
    // ao_hiz_pass.wgsl): the inner loop runs the steps until one's ray point lies
    // behind the front plane of its texel's triangle; the back-layer test of that
    // step runs after it, then the step's exact test, and the steps go on. A CPU
    // adapter executes every branch of a loop body for all its lanes, so the back
    // plane's two fetches inside the loop were paid at every step. The same tests
    // in the same order; with one layer the outer loop runs once.
    var k = 0u;
    loop {
        var at = vec2i(0);
        var tri: PsTri;
//!if LAYERS
        var pending = false;
        var x = vec3f(0.0);
        var t_x = 0.0;
//!endif
        for (; k < n_steps; k++) {
            let f = (f32(k) + jitter) / f32(n_steps);
            at = vec2i(floor(mix(s0, s1, f)));
            if (!ps_in_bounds(at, size)) {
                break;  // left the screen: nothing more is known along this direction
            }
            tri = ps_load_triangle(at);
//!if LAYERS
            // Inside the texel's solid (lib_layers.wgsl)? Not on our own triangle: a
            // ray that leaves its plane stays in front of it.
            if (tri.id != 0u && tri.id != own_id) {
                // the step's ray point (screen parameter f * g of the unclipped segment)
                let l = ps_ray_fraction(f * end.g, clip_o.w, end.clip_e.w);
                t_x = end.reach * l;
                x = o + w * t_x;
                if (ps_behind_front(x, tri.v0, tri.v1, tri.v2)) {
                    pending = true;
                    break;
                }
            }
//!endif
            if (tri.id == 0u || tri.id == last_id || tri.id == own_id) {
                continue;  // empty texel, or the triangle just tested, or our own
            }
            last_id = tri.id;
            let t = ps_intersect_triangle(o, w, tri.v0, tri.v1, tri.v2, r);
            if (t > 0.0) {
                return ps_hit_weight(t, r);
            }
        }
//!if LAYERS
        if (pending) {
            if (ps_inside_back(x, at)) {
                return ps_hit_weight(t_x, r);  // inside the texel's solid
            }
//!if PEEL
            // Behind the texel's solid: what lies behind it there (the peel layer).
            let t_peel = ps_peel_hit(o, w, r, at, own_id, &last_peel);
            if (t_peel > 0.0) {
                return ps_hit_weight(t_peel, r);
            }
//!endif
            k++;
            if (tri.id != last_id) {  // not empty and not our own: checked above
                last_id = tri.id;
                let t = ps_intersect_triangle(o, w, tri.v0, tri.v1, tri.v2, r);
                if (t > 0.0) {
                    return ps_hit_weight(t, r);
                }
            }
            continue;
        }
//!endif
        return 0.0;  // off screen, or every step taken
    }
    return 0.0;  // not reached: every path through the loop returns (naga wants it)
}

//!if ADAPTIVE
//! include "lib_adaptive.wgsl"

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3u, @builtin(local_invocation_index) li: u32) {
    ps_tile_start(li);
    var px: PsAoPixel;
    let covered = ps_ao_pixel(gid, &px);  // no return before the barriers
    let samples = max(ps_frame_counts.samples, 1u);
    let first = ps_frame_counts.frame_index * samples;
    var ray: PsAoRay;
    var occlusion = 0.0;
    if (covered) {
        ray = ps_ao_ray(gid, px);
        occlusion = ps_march_direction(ray, first);
    }
    let others = ps_tile_others(occlusion > 0.0);
    if (!covered) {
        return;
    }
    // The count depends on the other pixels' first directions, not on this pixel's
    // own, so the mean of its directions stays an estimate of its A(x).
    let n = select(samples, 1u, others == 0u);
    for (var i = 1u; i < n; i++) {
        occlusion += ps_march_direction(ray, first + i);
    }
    let ao = clamp(1.0 - occlusion / f32(n), 0.0, 1.0);
    textureStore(out_ao, px.out, vec4f(ao));
}
//!else
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let ray = ps_ao_ray(gid, px);
    let samples = max(ps_frame_counts.samples, 1u);
    // Accumulation frame k continues this pixel's sequence at k * N with the same
    // rotation: K frames of N directions are the first K * N of one frame's.
    let first = ps_frame_counts.frame_index * samples;
    var occlusion = 0.0;
    for (var i = 0u; i < samples; i++) {
        occlusion += ps_march_direction(ray, first + i);
    }
    let ao = clamp(1.0 - occlusion / f32(samples), 0.0, 1.0);
    textureStore(out_ao, px.out, vec4f(ao));
}
//!endif
