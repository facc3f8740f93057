// AO pass (compute), psrao's slice estimator (--estimator slices): the thesis'
// exact tests against the stored triangles (chapter 3.2.2), with a pixel's
// directions grouped in slices as GTAO groups them (Jimenez, Wu, Pesce, Jarabo
// 2016, "Practical Real-Time Strategies for Accurate Indirect Occlusion").
// Every direction in the plane through the eye, the origin o and a screen
// direction omega projects onto one screen line, so one march along that line
// fetches the triangles every such direction can hit. Where the ray estimator
// (ao_pass.wgsl) spends one march per direction, this one tests each fetched
// triangle against the whole half-circle of the slice at once: the triangle cut
// with the slice plane is a chord, and a direction is occluded by it exactly
// when it meets the chord within the radius R, that is when its angle lies in
// the angular interval the chord's part inside the disk of radius R subtends
// from o. The half-circle is kept as vbao keeps it (lib_bitmask.wgsl: 32
// sectors, one test direction per sector at a jittered angle, GTAO's cosine
// weights per open sector, the ratio of the slices' open to their whole
// weight), so each slice is 32 exact ray tests for the price of one march, and
// the estimate's noise is that of the slice rotation alone.
// With --layers 2 the solid between a tap's front plane and its texel's back
// plane (lib_back.wgsl), along the eye ray through the tap, is a chord of the
// slice too: a direction that crosses it enters the texel's solid (the ray
// estimator's interval test, lib_layers.wgsl, at the same tap).
// Mapping: samples = slices (half a turn each: both sides of the pixel);
// steps = taps per side, spaced evenly with a jitter per slice out to the
// screen extent of the slice's half-disk, at most one per texel; the falloff
// is "none" (Settings.validate: a sector is occluded or not).
//! include "lib_screen.wgsl"
//! include "lib_bitmask.wgsl"
//! include "lib_march.wgsl"
//! include "storage_{STORAGE}.wgsl"
//!if LAYERS
//! include "lib_back.wgsl"
//!endif

// The slice's frame at o: t, the tangent of the hemisphere's rim towards +e1,
// and nh, the projected normal, both unit and in the slice plane; a point x
// (relative to o) has slice coordinates (x . t, x . nh), the hemisphere is
// y >= 0 and a direction at angle phi from nh (towards t) lies in sector
// coordinate 0.5 + phi / pi (0: gamma - pi/2 from v, lib_bitmask.wgsl).
struct PsSliceAxes {
    t: vec3f,
    nh: vec3f,
    m: vec3f,  // the slice plane's unit normal
}

fn ps_slice_2d(f: PsSliceAxes, x: vec3f) -> vec2f {
    return vec2f(dot(x, f.t), dot(x, f.nh));
}

// The sectors whose test direction meets segment a -> b (slice coordinates)
// within distance r of the origin: the segment clipped to the hemisphere
// (y >= 0, Liang-Barsky) and to the disk, then the interval between its ends' angles (along a
// segment in the closed upper half-plane the angle is monotone). Positive-form
// tests: a NaN end or an empty part marks nothing.
fn ps_chord_bits(a: vec2f, b: vec2f, r: f32, u: f32) -> u32 {
    let d = b - a;
    var s0 = 0.0;
    var s1 = 1.0;
    if (d.y > 0.0) {
        s0 = max(s0, -a.y / d.y);
    } else if (d.y < 0.0) {
        s1 = min(s1, -a.y / d.y);
    } else if (!(a.y >= 0.0)) {
        return 0u;
    }
    // The disk from the closest approach of the line to the origin (Haines,
    // Guenther, Akenine-Moller 2019, "Precision Improvements for Ray/Sphere
    // Intersection", Ray Tracing Gems ch. 7): r^2 - |c|^2 keeps its precision
    // where the chord is far longer than r (a floor's triangle and a small
    // radius), where ad^2 - dd (|a|^2 - r^2) cancels to noise.
    let dd = dot(d, d);
    var p0 = a;
    var p1 = a;
    if (dd > 0.0) {
        let sc = -dot(a, d) / dd;
        let c = a + d * sc;
        let h2 = r * r - dot(c, c);
        if (!(h2 >= 0.0)) {
            return 0u;  // the line passes outside the disk
        }
        let hs = sqrt(h2 / dd);
        s0 = max(s0, sc - hs);
        s1 = min(s1, sc + hs);
        if (!(s0 <= s1)) {
            return 0u;
        }
        // the ends from c, where they are within r of it: no far point's rounding
        p0 = c + d * (s0 - sc);
        p1 = c + d * (s1 - sc);
    } else if (!(dot(a, a) <= r * r)) {
        return 0u;  // a point outside the disk
    }
    let h0 = 0.5 + atan2(p0.x, max(p0.y, 0.0)) / PS_PI;
    let h1 = 0.5 + atan2(p1.x, max(p1.y, 0.0)) / PS_PI;
    let lo = min(h0, h1);
    let hi = max(h0, h1);
    if (!(lo <= hi)) {
        return 0u;
    }
    return vb_sector_bits(lo, hi, u);
}

// Where edge a -> b (signed distances da, db from the slice plane, on either
// side of it) crosses the plane.
fn ps_edge_cut(xa: vec3f, da: f32, xb: vec3f, db: f32) -> vec3f {
    return xa + (xb - xa) * (da / (da - db));
}

// The sectors of triangle x0 x1 x2 (relative to o): its chord with the slice
// plane, between the two edges whose ends lie on either side (a vertex on the
// plane counted on the + side, so that exactly two or no edges cross; the cut
// of the edge that does not cross is never selected, whatever it computes).
fn ps_triangle_bits(f: PsSliceAxes, x0: vec3f, x1: vec3f, x2: vec3f, r: f32, u: f32) -> u32 {
    let d = vec3f(dot(x0, f.m), dot(x1, f.m), dot(x2, f.m));
    let s = d >= vec3f(0.0);
    if (all(s) || !any(s)) {
        return 0u;
    }
    let c01 = ps_edge_cut(x0, d.x, x1, d.y);
    let c12 = ps_edge_cut(x1, d.y, x2, d.z);
    let c20 = ps_edge_cut(x2, d.z, x0, d.x);
    let pa = select(c12, c01, s.x != s.y);
    let pb = select(c12, c20, s.z != s.x);
    return ps_chord_bits(ps_slice_2d(f, pa), ps_slice_2d(f, pb), r, u);
}

//!if LAYERS
// The sectors of the solid of texel `at` along the eye ray `dir` through the
// tap: from the front triangle's plane (normal nf through v0) to the texel's
// back plane, where it has one behind the front (a grazing back plane is cut at
// 1e4 times the front's distance, as vbao cuts it).
fn ps_solid_bits(f: PsSliceAxes, o: vec3f, dir: vec3f, nf: vec3f, v0: vec3f, at: vec2i, r: f32, u: f32) -> u32 {
    let bp = ps_back_point(at);
    if (bp.w == 0.0) {
        return 0u;  // no back face of the same closed mesh: no thickness known
    }
    let bn = ps_back_normal(at).xyz;
    let tf = dot(nf, v0) / dot(nf, dir);
    let tb = dot(bn, bp.xyz) / dot(bn, dir);
    if (!(tf > 0.0 && tb > tf && ps_is_finite(tb))) {
        return 0u;
    }
    let front = dir * tf - o;
    let back = dir * min(tb, tf * 1e4) - o;
    return ps_chord_bits(ps_slice_2d(f, front), ps_slice_2d(f, back), r, u);
}
//!endif

// Screen length (pixels, inside the viewport) of the march of direction w from
// the pixel's origin out to R.
fn ps_side_length(ray: PsAoRay, w: vec3f, r: f32, fsize: vec2f) -> f32 {
    let end = ps_march_end(ray.o, w, r, ray.clip_o, ray.s0, fsize);
    let len = length(end.se - ray.s0) * end.g;
    return select(0.0, len, ps_is_finite(len));
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        return;
    }
    let ray = ps_ao_ray(gid, px);
    let o = ray.o;
    let n = px.normal.xyz;
    let v = -normalize(o);  // towards the eye (the origin): the slice planes hold it
    let r = ps_frame.radius;
    let size = ps_frame.size;
    let fsize = vec2f(size);
    let slices = max(ps_frame_counts.samples, 1u);
    let h = ps_ss_noise(gid.xy);
    let rot = ps_unit(ps_ss_shift(gid.xy).x);
    var visibility = 0.0;
    var full = 0.0;
    for (var sl = 0u; sl < slices; sl++) {
        let frame = ps_ss_slice(sl, slices, rot, v, n);
        if (!(frame.np_len > 1e-6)) {
            continue;  // normal along the slice axis: the slice has no weight
        }
        let gamma = ps_ss_slice_gamma(frame, v);
        let cg = cos(gamma);
        let sg = sin(gamma);
        let axes = PsSliceAxes(cg * frame.e1 - sg * v, sg * frame.e1 + cg * v, cross(frame.e1, v));
        let jitter = ps_unit(ps_pcg(h + sl * 0x68bc21ebu));
        let u = vb_sector_offset(h, sl);
        var occluded = 0u;
        for (var side = 0u; side < 2u; side++) {
            let sgn = select(-1.0, 1.0, side == 0u);
            let omega = sgn * frame.omega;
            // the side's screen extent: the longest of the rim's direction, the
            // one across the view and the one half-way towards the eye
            let across = sgn * frame.e1;
            let len = max(
                max(ps_side_length(ray, sgn * axes.t, r, fsize), ps_side_length(ray, across, r, fsize)),
                ps_side_length(ray, normalize(across + v), r, fsize),
            );
            let n_steps = min(ray.steps, u32(ceil(len)) + 1u);
            var last_id = ray.own_id;
            for (var k = 0u; k < n_steps; k++) {
                let spx = ray.s0 + omega * (len * (f32(k) + jitter) / f32(n_steps));
                let at = vec2i(floor(spx));
                if (!ps_in_bounds(at, size)) {
                    break;  // left the screen: nothing more is known along this side
                }
                let tri = ps_load_triangle(at);
                if (tri.id == 0u || tri.id == ray.own_id) {
                    continue;  // empty texel, or our own triangle (a ray leaving its plane)
                }
//!if LAYERS
                let dir = ps_camera_dir(spx, fsize, ps_frame.ray_x.xyz, ps_frame.ray_y.xyz, ps_frame.ray_z.xyz);
                let nf = cross(tri.v1 - tri.v0, tri.v2 - tri.v0);
                occluded |= ps_solid_bits(axes, o, dir, nf, tri.v0, at, r, u);
//!endif
                if (tri.id == last_id) {
                    continue;  // its chord is marked already
                }
                last_id = tri.id;
                occluded |= ps_triangle_bits(axes, tri.v0 - o, tri.v1 - o, tri.v2 - o, r, u);
            }
        }
        let vis = vb_slice_visibility(occluded, gamma);
        visibility += frame.np_len * vis.x;
        full += frame.np_len * vis.y;
    }
    let a = select(1.0, visibility / full, full > 0.0);
    textureStore(out_ao, px.out, vec4f(clamp(a, 0.0, 1.0)));
}
