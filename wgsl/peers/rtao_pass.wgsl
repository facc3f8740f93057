// RTAO pass (compute): a full-scene GPU ray tracer with the reference's
// estimator, the accuracy ceiling on the GPU. The BVH (wgpu_psrao/bvh.py,
// binned SAH, built on the CPU) is traversed with a stack; triangles come from
// the mesh buffers (camera-relative float32) and are tested with the watertight
// test of lib_intersect. Directions and the ray origin are those of the psrao
// pass (cosine-weighted R2 with a per-pixel shift; offset along the geometric
// normal by the renderer's self_offset plus float32 rounding at |p|), so the
// two differ only in which triangles they can see.
// Mapping: samples = rays per pixel; steps unused; radius = ray length R.
// falloff none: any hit ends a ray; otherwise the nearest hit is weighted.
//! include "lib_screen.wgsl"
//! include "lib_sequence.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_mesh.wgsl"

@group(0) @binding(5) var<storage, read> bvh_nodes: array<vec4f>;
@group(0) @binding(6) var<storage, read> bvh_order: array<u32>;

const STACK_SIZE: u32 = 64u;

// Slab test against [lo, hi], padded by a few ulps so rounding cannot cull a
// box the ray grazes (the bounds are already rounded outwards on the CPU).
fn hits_box(o: vec3f, inv: vec3f, lo: vec3f, hi: vec3f, t_max: f32) -> bool {
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let tn = min(t0, t1);
    let tf = max(t0, t1);
    let t_near = max(max(tn.x, tn.y), max(tn.z, 0.0));
    let t_far = min(min(tf.x, tf.y), min(tf.z, t_max));
    return t_near <= t_far * 1.0000005;
}

// Nearest hit within t_max (any hit when FALLOFF == 0), or -1.
fn trace(o: vec3f, d: vec3f, t_max_in: f32) -> f32 {
    // 1/d with zero components replaced by a huge finite value (no Inf in WGSL)
    let tiny = vec3f(1e-30);
    let dd = select(d, select(-tiny, tiny, d >= vec3f(0.0)), abs(d) < tiny);
    let inv = 1.0 / dd;
    var t_max = t_max_in;
    var best = -1.0;
    var stack: array<u32, STACK_SIZE>;
    var sp = 0u;
    var node = 0u;
    let n_nodes = arrayLength(&bvh_nodes) / 2u;
    // "While-while" traversal (Aila and Laine 2009, "Understanding the Efficiency
    // of Ray Traversal on GPUs"): the inner loop walks the tree until this lane
    // reaches a leaf its ray enters, or is done; the leaf's triangles are tested
    // after it. Lanes run in lock step and a CPU adapter executes every branch of
    // a loop body masked, so nesting the leaf test in the walk made every node
    // visit pay for it. The same visits and tests in the same order.
    loop {
        var leaf = vec2u(0u);  // (first, count) of the leaf to test
        loop {
            if (node >= n_nodes) {
                break;
            }
            let a = bvh_nodes[2u * node];
            let b = bvh_nodes[2u * node + 1u];
            var descend = false;
            if (hits_box(o, inv, a.xyz, b.xyz, t_max)) {
                let first = bitcast<u32>(a.w);
                let count = bitcast<u32>(b.w);
                if (count == 0u) {
                    if (sp < STACK_SIZE) {
                        stack[sp] = first + 1u;
                        sp++;
                    }
                    node = first;
                    descend = true;
                } else {
                    leaf = vec2u(first, count);
                }
            }
            if (!descend) {
                if (sp == 0u) {
                    node = n_nodes;  // the walk ends after this leaf, if any
                } else {
                    sp--;
                    node = stack[sp];
                }
            }
            if (leaf.y > 0u) {
                break;
            }
        }
        if (leaf.y == 0u) {
            break;
        }
        for (var k = 0u; k < leaf.y; k++) {
            let tri = ps_mesh_triangle(bvh_order[leaf.x + k]);
            let t = ps_intersect_triangle(o, d, tri.v0, tri.v1, tri.v2, t_max);
            if (t > 0.0) {
                best = t;
                t_max = t;
                if (FALLOFF == 0u) {
                    return best;
                }
            }
        }
    }
    return best;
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
    let n = px.normal.xyz;
    let basis = ps_onb(n);
    let r = ps_frame.radius;
    let o = p + n * ps_origin_offset(p);
    let shift = ps_ss_shift(gid.xy);
    let samples = max(ps_frame_counts.samples, 1u);
    var occlusion = 0.0;
    for (var i = 0u; i < samples; i++) {
        let w = basis * ps_cosine_hemisphere(ps_sequence(i, shift, 0u));
        let t = trace(o, w, r);
        if (t > 0.0) {
            occlusion += ps_hit_weight(t, r);
        }
    }
    textureStore(out_ao, px.out, vec4f(clamp(1.0 - occlusion / f32(samples), 0.0, 1.0)));
}
