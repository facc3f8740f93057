// AO pass, slices (--slice-rays M, linear march; docs/march.md "Slices"): the
// same exact tests as the thesis' march (ao_pass.wgsl), but the directions come
// in slices. Every ray from the shading point o that lies in a plane through the
// eye projects onto one screen line through o's pixel, so one march along each
// half of that line fetches the triangles under it once and tests them against
// all M rays of that half-slice, where the thesis marches each ray alone.
//
// The estimator (the slice decomposition of GTAO, Jimenez et al. 2016,
// "Practical Realtime Strategies for Accurate Indirect Occlusion", sampled
// instead of integrated analytically): with v the unit vector from o to the eye,
// slice angle phi in [0, pi) and w(theta) = cos(theta) v + sin(theta) t(phi),
// the solid angle is |sin theta| dtheta dphi, so
//   1 - A = (1/pi) int_0^pi dphi int V(w) (n . w)+ |sin theta| dtheta.
// With n . w = |n_p| cos(theta - gamma) (n_p: n projected into the slice), per
// half-slice theta is drawn from |sin theta| over the part of the hemisphere on
// that side of v (inverse CDF through cos theta, stratified over the M rays), and
// each ray that hits counts |n_p| cos(theta - gamma) Z / M, Z the mass of
// |sin theta| on that side: unbiased, and an unoccluded pixel is exactly 1.
//! include "lib_ao.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_march.wgsl"
//! include "lib_sampling.wgsl"
//! include "storage_{STORAGE}.wgsl"
//!if LAYERS
//! include "lib_layers.wgsl"
//!endif

// Rays per half-slice (settings.slice_rays, at most PS_MAX_SLICE_RAYS).
override SLICE_RAYS: u32 = 4u;
const PS_MAX_SLICE_RAYS: u32 = 8u;

// One ray of a half-slice: its direction, its weight when it hits, and its march
// segment (lib_march.wgsl) with the length of its screen segment before and
// after the viewport clip.
struct SliceRay {
    w: vec3f,
    weight: f32,
    reach: f32,
    clip_w: f32,
    len: f32,
    clipped: f32,
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let size = ps_frame.size;
    let p = px.position.xyz;
    let n = px.normal.xyz;
    let own_id = ps_load_id(px.texel);
    let r = ps_frame.radius;
    let fsize = vec2f(size);

    let o = p + n * ps_origin_offset(p);
    let clip_o = ps_frame.view_proj * vec4f(o, 1.0);
    let s0 = ps_clip_to_pixel(clip_o, fsize);
    // The eye is the origin of camera-relative space.
    let v = normalize(-o);
    let frame = ps_onb(v);

    let h = ps_hash3(gid.x, gid.y, ps_frame.seed);
    let shift = ps_pixel_shift(gid.xy, ps_frame.seed, ps_frame_counts.noise);
    let slices = max(ps_frame_counts.samples, 1u);
    let steps = max(ps_frame_counts.steps, 1u);
    let m = min(SLICE_RAYS, PS_MAX_SLICE_RAYS);
    // As the thesis' march: accumulation frame k continues the sequence at k * N.
    let first = ps_frame_counts.frame_index * slices;
    var occlusion = 0.0;
    for (var i = 0u; i < slices; i++) {
        let j = first + i;
        let u = ps_r2(j, shift);
        let phi = PS_PI * u.x;
        let t = cos(phi) * frame[0] + sin(phi) * frame[1];
        let nv = dot(n, v);
        let nt = dot(n, t);
        let n_len = length(vec2f(nv, nt));
        let gamma = atan2(nt, nv);
        // the hemisphere's part of the slice: cos(theta - gamma) > 0
        let lo = max(gamma - 0.5 * PS_PI, -PS_PI);
        let hi = min(gamma + 0.5 * PS_PI, PS_PI);
        for (var side = 0u; side < 2u; side++) {
            let a = select(lo, max(lo, 0.0), side == 1u);
            let b = select(min(hi, 0.0), hi, side == 1u);
            let ca = cos(a);
            let cb = cos(b);
            let mass = select(cb - ca, ca - cb, side == 1u);  // int |sin theta| over [a, b]
            if (!(b > a && mass > 0.0)) {
                continue;
            }
            var rays: array<SliceRay, PS_MAX_SLICE_RAYS>;
            var longest = 0.0;
            var line = vec2f(0.0);
            for (var k = 0u; k < m; k++) {
                let uk = (f32(k) + u.y) / f32(m);  // stratified over the half-slice's rays
                let c = clamp(select(cb - uk * mass, ca - uk * mass, side == 1u), -1.0, 1.0);
                let theta = select(-acos(c), acos(c), side == 1u);
                let w = cos(theta) * v + sin(theta) * t;
                let weight = n_len * max(cos(theta - gamma), 0.0) * mass / f32(m);
                let end = ps_march_end(o, w, r, clip_o, s0, fsize);
                let len = length(end.se - s0);
                let clipped = select(0.0, len * end.g, len > 0.0);
                rays[k] = SliceRay(w, weight, end.reach, end.clip_e.w, len, clipped);
                if (clipped > longest) {
                    longest = clipped;
                    line = (end.se - s0) / len;
                }
            }
            // Never more steps than texels on the longest segment.
            let n_steps = min(steps, u32(ceil(longest)) + 1u);
            let jitter = ps_unit(ps_pcg(h + (2u * j + side) * 0x68bc21ebu));
            var live = (1u << m) - 1u;
            var last_id = own_id;
            for (var q = 0u; q < n_steps && live != 0u; q++) {
                let dist = (f32(q) + jitter) / f32(n_steps) * longest;
                let at = vec2i(floor(s0 + line * dist));
                if (!ps_in_bounds(at, size)) {
                    break;
                }
                let tri = ps_load_triangle(at);
                if (tri.id == 0u || tri.id == own_id) {
                    continue;
                }
//!if LAYERS
                // Inside the texel's solid (lib_layers.wgsl): the rays whose segment
                // reaches this texel, at their point over it.
                // The back plane is fetched once per step, for the first ray behind
                // the front one.
                var back = PsBackPlane(vec4f(0.0), vec3f(0.0));
                var fetched = false;
                for (var k = 0u; k < m; k++) {
                    let ray = rays[k];
                    if ((live & (1u << k)) == 0u || !(dist <= ray.clipped)) {
                        continue;
                    }
                    let l = ps_ray_fraction(dist / ray.len, clip_o.w, ray.clip_w);
                    let t_x = ray.reach * l;
                    let x = o + ray.w * t_x;
                    if (!ps_behind_front(x, tri.v0, tri.v1, tri.v2)) {
                        continue;
                    }
                    if (!fetched) {
                        back = ps_back_plane(at);
                        fetched = true;
                    }
                    if (ps_in_front_of_back(x, back)) {
                        occlusion += ray.weight * ps_hit_weight(t_x, r);
                        live &= ~(1u << k);
                    }
                }
//!endif
                if (tri.id == last_id) {
                    continue;  // tested at the step before
                }
                last_id = tri.id;
                for (var k = 0u; k < m; k++) {
                    if ((live & (1u << k)) == 0u) {
                        continue;
                    }
                    let hit = ps_intersect_triangle(o, rays[k].w, tri.v0, tri.v1, tri.v2, r);
                    if (hit > 0.0) {
                        occlusion += rays[k].weight * ps_hit_weight(hit, r);
                        live &= ~(1u << k);
                    }
                }
            }
        }
    }
    let ao = clamp(1.0 - occlusion / f32(slices), 0.0, 1.0);
    textureStore(out_ao, px.out, vec4f(ao));
}
