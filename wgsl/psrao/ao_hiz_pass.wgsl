// AO pass (compute), hierarchical march (issue 10, docs/march.md). Same
// directions, segment and estimator as the thesis' linear march (ao_pass.wgsl),
// a different search along each direction's screen segment:
// - every texel the segment crosses is visited (a conservative 2D DDA over the
//   integer cell the ray is in, never a float position rounded to a cell);
// - a depth pyramid (hiz_*_pass.wgsl) skips cells whose surface the ray passes
//   entirely in front of or behind: hierarchical-Z traversal (Uludag 2014,
//   "Hi-Z Screen-Space Cone-Traced Reflections"; McGuire and Mara 2014,
//   "Efficient GPU Screen-Space Ray Tracing"), for occlusion rays that stop at
//   the first hit: up a level after a skip, down a level where a cell may hold
//   a crossing, the tests at level 0;
// - at a visited texel: the exact watertight test against its stored triangle
//   (as the linear march), and a crossing of the texel's patch (its plane within
//   its footprint, lib_patch.wgsl), so the front surface is closed at any
//   tessellation. Between two texels whose surfaces continue each other, a ray
//   in front of the first at their shared edge and behind the second there
//   passed through the step between the two planes: a hit too (watertight).
// --steps caps the traversal iterations per direction (one pyramid fetch each);
// directions the cap cuts short are counted (ps_march_stats) and count as open.
//! include "lib_ao.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_march.wgsl"
//! include "lib_patch.wgsl"
//! include "lib_sampling.wgsl"
//! include "lib_sequence.wgsl"
//! include "storage_{STORAGE}.wgsl"
//!if LAYERS
//! include "lib_layers.wgsl"
//!endif

// Pyramid level l is mip l of in_hiz: (near, far) 1/depth per cell.
@group(0) @binding(40) var in_hiz: texture_2d<f32>;
@group(0) @binding(41) var in_hiz_patch: texture_2d<f32>;
@group(0) @binding(42) var<storage, read_write> ps_march_stats: MarchStats;
//!if ITERATIONS
@group(0) @binding(43) var out_iterations: texture_storage_2d<r32float, write>;
//!endif

// One direction's screen segment a -> a + d (pixels) and the 3D ray under it:
// o + t w for t in [0, tb]; clip w (= view depth) wo at a and wb at the end;
// inv_d = 1 / d per axis (0 where d is 0: that axis never exits).
struct PsSegment {
    o: vec3f,
    w: vec3f,
    a: vec2f,
    d: vec2f,
    inv_d: vec2f,
    wo: f32,
    wb: f32,
    tb: f32,
    iz_o: f32,  // 1 / wo
    iz_b: f32,  // 1 / wb
}

// Ray parameter t at screen parameter f (perspective-correct: 1/w is affine in
// screen space, so t = tb f wo / (f wo + (1 - f) wb)).
fn seg_t(s: PsSegment, f: f32) -> f32 {
    return s.tb * (f * s.wo) / (f * s.wo + (1.0 - f) * s.wb);
}

// Inverse view depth of the ray at screen parameter f: affine in f.
fn seg_iz(s: PsSegment, f: f32) -> f32 {
    return mix(s.iz_o, s.iz_b, f);
}

// Screen parameter of ray parameter t in [0, tb].
fn seg_f(s: PsSegment, t: f32) -> f32 {
    let l = t / s.tb;
    return l * s.wb / (s.wo + l * (s.wb - s.wo));
}

struct PsMarchResult {
    t: f32,  // distance of the first hit, or -1: open
    iterations: u32,
    cut: bool,  // the cap ended the march before the segment's end
}

// The far screen parameter at which the segment leaves the axis-aligned cell
// [lo, hi) (pixels), and whether it leaves through an x side.
fn cell_exit(s: PsSegment, lo: vec2f, hi: vec2f) -> vec2f {
    let side = select(lo, hi, s.d > vec2f(0.0));
    let fe = select(vec2f(PS_BIG), (side - s.a) * s.inv_d, s.d != vec2f(0.0));
    return vec2f(min(fe.x, fe.y), select(0.0, 1.0, fe.x <= fe.y));
}

// The texel just past the cell [lo, hi) (integer texels) where the segment
// leaves it at f, through an x side or a y side. The other coordinate comes from
// the exit point, clamped into the cell and never backwards, so rounding can
// neither skip a texel row nor revisit one.
fn next_texel(s: PsSegment, cur: vec2i, lo: vec2i, hi: vec2i, f: f32, by_x: bool) -> vec2i {
    let e = s.a + f * s.d;
    var out = cur;
    if (by_x) {
        out.x = select(lo.x - 1, hi.x, s.d.x > 0.0);
        var y = clamp(i32(floor(e.y)), lo.y, hi.y - 1);
        if (s.d.y > 0.0) { y = max(y, cur.y); }
        if (s.d.y < 0.0) { y = min(y, cur.y); }
        if (s.d.y == 0.0) { y = cur.y; }
        out.y = y;
    } else {
        out.y = select(lo.y - 1, hi.y, s.d.y > 0.0);
        var x = clamp(i32(floor(e.x)), lo.x, hi.x - 1);
        if (s.d.x > 0.0) { x = max(x, cur.x); }
        if (s.d.x < 0.0) { x = min(x, cur.x); }
        if (s.d.x == 0.0) { x = cur.x; }
        out.x = x;
    }
    return out;
}

// The edge bit of the side through which a texel is entered.
fn entry_edge(s: PsSegment, by_x: bool) -> u32 {
    if (by_x) {
        return select(PS_EDGE_RIGHT, PS_EDGE_LEFT, s.d.x > 0.0);
    }
    return select(PS_EDGE_DOWN, PS_EDGE_UP, s.d.y > 0.0);
}

// The part [fa, fb] of [f0, f1] (inside texel t) that lies in the texel's patch:
// on a side that does not continue (mask bit clear) the patch stops at the
// pixel centre's line. Empty when fa > fb.
fn patch_span(s: PsSegment, t: vec2i, mask: u32, f0: f32, f1: f32) -> vec2f {
    var fa = f0;
    var fb = f1;
    let c = vec2f(t) + 0.5;
    if ((mask & PS_EDGE_LEFT) == 0u) {  // x >= c.x
        if (s.d.x > 0.0) { fa = max(fa, (c.x - s.a.x) * s.inv_d.x); }
        if (s.d.x < 0.0) { fb = min(fb, (c.x - s.a.x) * s.inv_d.x); }
        if (s.d.x == 0.0 && s.a.x < c.x) { fb = -1.0; }
    }
    if ((mask & PS_EDGE_RIGHT) == 0u) {  // x <= c.x
        if (s.d.x > 0.0) { fb = min(fb, (c.x - s.a.x) * s.inv_d.x); }
        if (s.d.x < 0.0) { fa = max(fa, (c.x - s.a.x) * s.inv_d.x); }
        if (s.d.x == 0.0 && s.a.x > c.x) { fb = -1.0; }
    }
    if ((mask & PS_EDGE_UP) == 0u) {  // y >= c.y
        if (s.d.y > 0.0) { fa = max(fa, (c.y - s.a.y) * s.inv_d.y); }
        if (s.d.y < 0.0) { fb = min(fb, (c.y - s.a.y) * s.inv_d.y); }
        if (s.d.y == 0.0 && s.a.y < c.y) { fb = -1.0; }
    }
    if ((mask & PS_EDGE_DOWN) == 0u) {  // y <= c.y
        if (s.d.y > 0.0) { fb = min(fb, (c.y - s.a.y) * s.inv_d.y); }
        if (s.d.y < 0.0) { fa = max(fa, (c.y - s.a.y) * s.inv_d.y); }
        if (s.d.y == 0.0 && s.a.y > c.y) { fb = -1.0; }
    }
    return vec2f(fa, fb);
}

//!if LAYERS
// The part [lo, hi] of [0, 1] where a value affine on it, a at 0 and b at 1, is
// <= 0 (empty: lo > hi). Positive-form tests: NaN gives the empty part.
fn part_not_above(a: f32, b: f32) -> vec2f {
    if (a <= 0.0 && b <= 0.0) {
        return vec2f(0.0, 1.0);
    }
    if (a <= 0.0 && b > 0.0) {
        return vec2f(0.0, a / (a - b));
    }
    if (a > 0.0 && b <= 0.0) {
        return vec2f(a / (a - b), 1.0);
    }
    return vec2f(1.0, 0.0);
}

// The ray distances [t_in, t_out] in the screen span [fa0, fb0] of texel `c` (its
// centre) over which the ray is inside the texel's solid, (PS_BIG, PS_BIG) where
// it is nowhere: behind its front plane pt and in front of its back plane (bn, bp:
// lib_layers.wgsl), and between the two planes' depths at the centre. The planes are exact along
// the centre's eye ray only; away from it a grazing back plane (a pole's top
// cap seen from below) bounds nothing, and the solid it left open reached back
// to the wall behind the pole (over-occlusion there, 128x96). Within the clamp
// the planes' distances and the inverse depth are each affine along the span,
// so every condition holds on one interval.
fn solid_inside(s: PsSegment, pt: PsPatch, bn: vec3f, bp: vec3f, fa0: f32, fb0: f32, c: vec2f) -> vec2f {
    let izf = ps_plane_inv_depth(c, pt.n, pt.n * pt.d);
    let izb = ps_plane_inv_depth(c, bn, bp);
    let ia = seg_iz(s, fa0);
    let ib = seg_iz(s, fb0);
    let p1 = part_not_above(ia - izf, ib - izf);  // not nearer than the front
    let p2 = part_not_above(izb - ia, izb - ib);  // not farther than the back
    let u0 = max(p1.x, p2.x);
    let u1 = min(p1.y, p2.y);
    if (!(u0 <= u1)) {
        return vec2f(PS_BIG);
    }
    let fa = fa0 + (fb0 - fa0) * u0;
    let fb = fa0 + (fb0 - fa0) * u1;
    let ta = seg_t(s, fa);
    let tb = seg_t(s, fb);
    let xa = s.o + ta * s.w;
    let xb = s.o + tb * s.w;
    let behind = part_not_above(dot(pt.n, xa) - pt.d, dot(pt.n, xb) - pt.d);
    let before = part_not_above(dot(bn, bp - xa), dot(bn, bp - xb));
    let lo = max(behind.x, before.x);
    let hi = min(behind.y, before.y);
    if (lo <= hi) {
        return vec2f(ta + (tb - ta) * lo, ta + (tb - ta) * hi);
    }
    return vec2f(PS_BIG);
}
//!endif

fn ps_march_hiz(s: PsSegment, own_id: u32, r: f32, cap: u32, levels: u32) -> PsMarchResult {
    let top = max(levels, 1u) - 1u;
    var out = PsMarchResult(-1.0, 0u, false);
    var best = PS_BIG;  // nearest exact-test hit so far (falloff weights need the nearest)
    var f_end = 1.0;
    var last_id = own_id;
//!if PEEL
    var last_peel = own_id;
//!endif
    // Leave the start texel (the pixel's own surface: nothing to test there).
    var cur = vec2i(floor(s.a));
    var ex = cell_exit(s, vec2f(cur), vec2f(cur + 1));
    var f = clamp(ex.x, 0.0, f_end);
    var by_x = ex.y > 0.5;
    cur = next_texel(s, cur, cur, cur + 1, f, by_x);
    // Whether the ray, where it enters `cur`, is known to be in front of the
    // surface of the texel it came from (the riser test needs it).
    var front_before = true;
    var level = 0u;
    // Aila and Laine's "while-while" traversal (2009, "Understanding the
    // Efficiency of Ray Traversal on GPUs"): the inner loop only walks the
    // pyramid, until this lane has a level-0 texel to test or is done; the texel
    // tests run after it, once for the lanes that found one. Lanes that run in
    // lock step (a CPU adapter's SIMD lanes execute every branch of a loop body,
    // masked) then pay for the heavy test once per found texel, not at every
    // traversal step of any lane. The same steps in the same order as one loop.
    loop {
        var found = false;
        var f_exit = f;
        var exit_by_x = by_x;
        loop {
            if (!(f < f_end) || !ps_in_bounds(cur, ps_frame.size)) {
                break;
            }
            if (out.iterations >= cap) {
                out.cut = true;
                break;
            }
            out.iterations += 1u;
            let cell = cur >> vec2u(level);
            let lo = cell << vec2u(level);
            let hi = (cell + 1) << vec2u(level);
            ex = cell_exit(s, vec2f(lo), vec2f(hi));
            f_exit = clamp(ex.x, f, f_end);
            exit_by_x = ex.y > 0.5;
            let bounds = textureLoad(in_hiz, cell, i32(level)).xy;  // (near, far) 1/depth
            let iz0 = seg_iz(s, f);
            let iz1 = seg_iz(s, f_exit);
            let in_front = min(iz0, iz1) > bounds.x;
            let behind = max(iz0, iz1) < bounds.y;
            if (!(in_front || behind)) {
                if (level > 0u) {
                    level -= 1u;  // a crossing may lie in this cell: look closer
                    continue;
                }
                found = true;  // level 0: test this texel
                break;
            }
            front_before = in_front;
            cur = next_texel(s, cur, lo, hi, f_exit, exit_by_x);
            by_x = exit_by_x;
            f = f_exit;
            // Skipped: try a coarser cell next, but only one not tried yet: the
            // parent of the cell just skipped was refused (that is how the march
            // got down here) unless the step left it.
            if (level < top && any((cur >> vec2u(level + 1u)) != (cell >> vec2u(1u)))) {
                level += 1u;
            }
        }
        if (!found) {
            break;
        }
        // Level 0: the texel's patch, then its stored triangle.
        let id = ps_load_id(cur);
        if (id == own_id) {
            front_before = true;  // the ray leaves its own plane in front of it
        } else {
            let pt = ps_patch_unpack(textureLoad(in_hiz_patch, cur, 0));
            let span = patch_span(s, cur, pt.mask, f, f_exit);
            var exit_front = false;
            var t_patch = PS_BIG;
//!if LAYERS
            let bp = ps_back_point(cur);
            // The ray distances of the patch span where the ray is in front of the
            // surface somewhere (the solid test below leaves them out).
            var in_front_span = vec2f(PS_BIG);
//!endif
            if (span.x <= span.y) {
                let ta = seg_t(s, span.x);
                let tb = seg_t(s, span.y);
                let xa = s.o + ta * s.w;
                let xb = s.o + tb * s.w;
                var sa = dot(pt.n, xa) - pt.d;  // > 0: in front (n faces the eye)
                var sb = dot(pt.n, xb) - pt.d;
                let edge = entry_edge(s, by_x);
                let entered = span.x == f && (pt.mask & edge) != 0u;
                // Entered over a ridge (docs/march.md, "Convex edges"), and behind
                // this plane somewhere (else no test below hits): the solid is
                // behind both planes, so the ray is in front of the surface where
                // it is in front of either.
                let ridge = (pt.mask & (edge << PS_CONVEX_SHIFT)) != 0u;
                if (entered && ridge && (sa <= 0.0 || sb <= 0.0)) {
                    let q = ps_patch_unpack(textureLoad(in_hiz_patch, cur + ps_neighbour_offset(countTrailingZeros(edge)), 0));
                    let pa = dot(q.n, xa) - q.d;
                    let pb = dot(q.n, xb) - q.d;
                    if (max(sa, pa) > 0.0 && max(sb, pb) <= 0.0) {
                        // in: when it has passed behind the later of the two
                        let ca = select(ta, ta + (tb - ta) * (pa / (pa - pb)), pa > 0.0);
                        let cb = select(ta, ta + (tb - ta) * (sa / (sa - sb)), sa > 0.0);
                        t_patch = max(ca, cb);
                    }
                    sa = max(sa, pa);
                    sb = max(sb, pb);
                } else if (entered && front_before && sa <= 0.0) {
                    t_patch = ta;  // through the step between two planes
                } else if ((sa > 0.0 && sb <= 0.0) || (sa <= 0.0 && sb > 0.0)) {
                    t_patch = ta + (tb - ta) * (sa / (sa - sb));
                }
//!if LAYERS
                // In front of the surface somewhere in the span: the solid test
                // below leaves the span out. Behind the front plane all across,
                // the span is inside the solid wherever the ray is also in front
                // of the back plane.
                if (!(sa <= 0.0 && sb <= 0.0)) {
                    in_front_span = vec2f(ta, tb);
                }
//!endif
//!if PEEL
                // Behind the front plane somewhere in the span and no crossing
                // found: the triangle behind the solid (the peel layer);
                // an exact hit of a real triangle, so testing more often than needed
                // adds none.
                if (t_patch == PS_BIG && (sa <= 0.0 || sb <= 0.0)) {
                    let t = ps_peel_hit(s.o, s.w, r, cur, own_id, &last_peel);
                    if (t > 0.0) {
                        best = min(best, t);
                        if (FALLOFF == 0u) {
                            break;
                        }
                        if (t < s.tb) {
                            f_end = min(f_end, seg_f(s, t));
                        }
                    }
                }
//!endif
                exit_front = span.y == f_exit && sb > 0.0;
            }
//!if LAYERS
            // The solid (solid_inside), tested once over the whole texel. Where the
            // ray is behind the front plane all across the patch span, the span
            // counts; past a side that does not continue the plane (a silhouette)
            // the patch stops at the centre line, but the solid does not stop
            // there: a thin object's texels are all silhouette, and the rays that
            // pass through it past the centre lines (a wall's rays into a pole from
            // behind) were open (thin, 256 directions: MAE 0.0026 -> 0.0019). There
            // the texel's solid counts too, as the linear march counts it over the
            // whole texel; its silhouette lies on average at the texel's edge. The
            // rest of the span, where the ray is in front of the surface (in front
            // of a plane, or of a ridge's other plane), is left out. One call site
            // instead of three: on a CPU adapter every branch of the loop body runs
            // masked, so its code costs whether or not a lane takes it (thin: the
            // AO pass 60 -> 52 ms at 192x144, 16 directions; the same AO with
            // falloff none, and within 1e-3 with a falloff: t rounds differently).
            let outside = !(span.x == f && span.y == f_exit);  // past a centre line
            if (bp.w != 0.0 && (t_patch == PS_BIG || FALLOFF != 0u) && (outside || in_front_span.x == PS_BIG)) {
                let bn = ps_back_normal(cur).xyz;
                let inside = solid_inside(s, pt, bn, bp.xyz, f, f_exit, vec2f(cur) + 0.5);
                var t_in = inside.x;
                if (t_in >= in_front_span.x && t_in < in_front_span.y) {
                    t_in = select(PS_BIG, in_front_span.y, inside.y >= in_front_span.y);
                }
                t_patch = min(t_patch, t_in);
            }
//!endif
            front_before = exit_front;
            if (t_patch < PS_BIG && FALLOFF == 0u) {
                best = t_patch;
                break;
            }
            // The exact test of the stored triangle, once per triangle: it
            // reaches beyond the texel (large triangles; thin objects, whose
            // silhouette texels hold half a patch).
            // The texel's plane is the triangle's: a ray that does not cross
            // it within R cannot hit the triangle (a cheap cull of the test).
            let t_plane = (pt.d - dot(pt.n, s.o)) / dot(pt.n, s.w);
            if (id != last_id && t_plane > 0.0 && t_plane <= r) {
                last_id = id;
                let tri = ps_load_triangle(cur);
                let t = ps_intersect_triangle(s.o, s.w, tri.v0, tri.v1, tri.v2, r);
                if (t > 0.0) {
                    best = min(best, t);
                    if (FALLOFF == 0u) {
                        break;  // any hit occludes fully: no need for the nearest
                    }
                    if (t < s.tb) {
                        f_end = min(f_end, seg_f(s, t));  // only nearer hits matter now
                    }
                }
            }
            if (t_patch < PS_BIG) {
                best = min(best, t_patch);
                break;
            }
        }
        cur = next_texel(s, cur, cur, cur + 1, f_exit, exit_by_x);
        by_x = exit_by_x;
        f = f_exit;
    }
    if (best < PS_BIG) {
        out.t = best;
        out.cut = false;
    }
    return out;
}

// What one direction found: its occlusion weight (0: open), the traversal's
// iterations and whether the cap cut it short.
struct PsHizDirection {
    weight: f32,
    iterations: u32,
    cut: bool,
}

// Direction j of the pixel's sequence.
fn ps_hiz_direction(ray: PsAoRay, j: u32) -> PsHizDirection {
    let o = ray.o;
    let clip_o = ray.clip_o;
    let s0 = ray.s0;
    let r = ps_frame.radius;
    let w = ray.basis * ps_cosine_hemisphere(ps_sequence(j, ray.shift, ray.start));
    let end = ps_march_end(o, w, r, clip_o, s0, vec2f(ps_frame.size));
    let reach = end.reach;
    let clip_e = end.clip_e;
    let se = end.se;
    let g = end.g;
    // The clipped end as a point of the ray.
    let l = ps_ray_fraction(g, clip_o.w, clip_e.w);
    let d = (se - s0) * g;
    let inv_d = select(vec2f(0.0), 1.0 / d, d != vec2f(0.0));
    let wb = mix(clip_o.w, clip_e.w, l);
    let seg = PsSegment(o, w, s0, d, inv_d, clip_o.w, wb, reach * l, 1.0 / clip_o.w, 1.0 / wb);
    if (!(seg.tb > 0.0)) {
        return PsHizDirection(0.0, 0u, false);  // nothing of it on screen in front of the eye
    }
    let res = ps_march_hiz(seg, ray.own_id, r, ray.steps, ps_frame_counts.hiz_levels);
    var weight = 0.0;
    if (res.t > 0.0) {
        weight = ps_hit_weight(res.t, r);
    }
    return PsHizDirection(weight, res.iterations, res.cut);
}

// A pixel's sum over its directions so far.
struct PsHizSum {
    occlusion: f32,
    iterations: u32,
    cut: u32,
}

fn ps_hiz_add(sum: ptr<function, PsHizSum>, d: PsHizDirection) {
    (*sum).occlusion += d.weight;
    (*sum).iterations += d.iterations;
    (*sum).cut += select(0u, 1u, d.cut);
}

// The pixel's AO from `n` directions, and what the march counts.
fn ps_hiz_store(px: PsAoPixel, sum: PsHizSum, n: u32) {
    let ao = clamp(1.0 - sum.occlusion / f32(n), 0.0, 1.0);
    textureStore(out_ao, px.out, vec4f(ao));
    if (sum.cut > 0u) {
        atomicAdd(&ps_march_stats.cut_short, sum.cut);
    }
    atomicAdd(&ps_march_stats.pixels, 1u);
    atomicMax(&ps_march_stats.max_iterations, sum.iterations);
//!if ITERATIONS
    textureStore(out_iterations, px.out, vec4f(f32(sum.iterations) / f32(n)));
//!endif
}

// Outside the covered pixels: no iterations (inside the image).
fn ps_hiz_uncovered(gid: vec3u) {
//!if ITERATIONS
//!if AO_HALF
    let out = vec2i(gid.xy);  // the AO's half grid (lib_ao.wgsl)
//!else
    let out = vec2i(gid.xy) - ps_guard();
//!endif
    if (all(out >= vec2i(0)) && all(vec2u(out) < ps_ao_size())) {
        textureStore(out_iterations, out, vec4f(0.0));
    }
//!endif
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
    var sum = PsHizSum(0.0, 0u, 0u);
    if (covered) {
        ray = ps_ao_ray(gid, px);
        ps_hiz_add(&sum, ps_hiz_direction(ray, first));
    }
    let others = ps_tile_others(sum.occlusion > 0.0);
    if (!covered) {
        ps_hiz_uncovered(gid);
        return;
    }
    let n = select(samples, 1u, others == 0u);
    for (var i = 1u; i < n; i++) {
        ps_hiz_add(&sum, ps_hiz_direction(ray, first + i));
    }
    ps_hiz_store(px, sum, n);
}
//!else
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var px: PsAoPixel;
    if (!ps_ao_pixel(gid, &px)) {
        ps_hiz_uncovered(gid);
        return;
    }
    let ray = ps_ao_ray(gid, px);
    let samples = max(ps_frame_counts.samples, 1u);
    // Accumulation frame k continues the pixel's sequence at k * N (as ao_pass.wgsl).
    let first = ps_frame_counts.frame_index * samples;
    var sum = PsHizSum(0.0, 0u, 0u);
    for (var i = 0u; i < samples; i++) {
        ps_hiz_add(&sum, ps_hiz_direction(ray, first + i));
    }
    ps_hiz_store(px, sum, samples);
}
//!endif
