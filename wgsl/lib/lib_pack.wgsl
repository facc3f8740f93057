// Packing of a vertex into one 32-bit word: k bits per axis (thesis section 3.2.1,
// figure 3.3: x in the high bits, then y, then z), quantized in a box that holds
// every vertex of the scene (not the view frustum: vertices of visible triangles
// often lie off-screen). Round-to-nearest with 2^k - 1 levels is exact at 0 and 1
// and unbiased (robustness.md, "Quantization to k bits"). The numpy mirror is
// wgpu_psrao/packing.py.
//! include "lib_frame.wgsl"
//! include "lib_math.wgsl"
//! include "lib_tri.wgsl"

// Shifts are taken modulo 32 in WGSL: (1 << 32) - 1 would be 0.
fn ps_field_mask(k: u32) -> u32 {
    return select((1u << k) - 1u, 0xffffffffu, k >= 32u);
}

// x in box units: NaN -> 0, clamps to [0, 1], rounds to nearest of 2^k - 1 levels.
fn ps_quantize(x: f32, k: u32) -> u32 {
    let mask = ps_field_mask(k);
    var xc = clamp(x, 0.0, 1.0);
    if (!ps_is_finite(x)) {
        // +Inf -> 1, -Inf and NaN -> 0 (decided by bits: min/max may misbehave on NaN)
        let bits = bitcast<u32>(x);
        xc = select(0.0, 1.0, bits == 0x7f800000u);
    }
    // f32(mask) rounds up to 2^k for k > 24; the min keeps the field in range.
    let q = min(u32(floor(0.5 + f32(mask) * xc)), mask);
    // At k = 32, f32(mask) = 2^32 and WGSL's u32() clamps it to 2^32 - 256, so
    // x = 1 would decode to 0.99999994: the top end is set exactly instead
    // (docs/robustness.md, fix 2).
    return select(q, mask, xc >= 1.0);
}

fn ps_dequantize(q: u32, k: u32) -> f32 {
    return f32(q) / f32(ps_field_mask(k));
}

fn ps_pack_vertex(p: vec3f, box_min: vec3f, inv_extent: vec3f, bits: vec3u) -> u32 {
    let u = (p - box_min) * inv_extent;
    let qx = ps_quantize(u.x, bits.x);
    let qy = ps_quantize(u.y, bits.y);
    let qz = ps_quantize(u.z, bits.z);
    // bits.y + bits.z <= 31 because every field has at least one bit.
    return (qx << (bits.y + bits.z)) | (qy << bits.z) | qz;
}

// A triangle's texel of the packed storage: its three vertices, then its id + 1
// (what the triangle pass's fragment stage and the compute back pass write).
fn ps_pack_triangle(tri: PsTri, box_min: vec3f, inv_extent: vec3f, bits: vec3u) -> vec4u {
    return vec4u(
        ps_pack_vertex(tri.v0, box_min, inv_extent, bits),
        ps_pack_vertex(tri.v1, box_min, inv_extent, bits),
        ps_pack_vertex(tri.v2, box_min, inv_extent, bits),
        tri.id,
    );
}

fn ps_unpack_vertex(w: u32, box_min: vec3f, extent: vec3f, bits: vec3u) -> vec3f {
    let qz = w & ps_field_mask(bits.z);
    let qy = (w >> bits.z) & ps_field_mask(bits.y);
    let qx = (w >> (bits.y + bits.z)) & ps_field_mask(bits.x);
    let u = vec3f(ps_dequantize(qx, bits.x), ps_dequantize(qy, bits.y), ps_dequantize(qz, bits.z));
    return box_min + extent * u;
}

// With --packing-frame mesh (renderer.packing_boxes) each mesh has its own box,
// and the fourth word holds the triangle's id + 1 in its low PS_ID_BITS and its
// box's index above them, so that the unpack, at every step of the march, reads
// the box without a search. With the scene's one box (pack_count = 0) the high
// bits are 0: the words of the thesis' frame, bit for bit.
const PS_ID_BITS: u32 = 28u;
const PS_ID_MASK: u32 = 0x0fffffffu;

// The packed words of a triangle (its id + 1 and box in the fourth), in its box:
// with a box per mesh, the last whose first triangle is at or below the triangle's.
fn ps_pack_triangle_in_box(tri: PsTri) -> vec4u {
    if (ps_frame_counts.pack_count == 0u || tri.id == 0u) {
        return ps_pack_triangle(tri, ps_frame.box_min.xyz, ps_frame.box_inv_extent.xyz, ps_frame.bits.xyz);
    }
    let k = ps_pack_box_of(tri.id);
    var words = ps_pack_triangle(tri, ps_frame_counts.pack_min[k].xyz, ps_frame_counts.pack_inv_extent[k].xyz, ps_frame.bits.xyz);
    words.w = tri.id | (k << PS_ID_BITS);
    return words;
}

// A texel's four words as the triangle they store, in its box and the frame's bits
// (the passes that pack a triangle in compute decode it as a later pass would load it).
fn ps_unpack_triangle(w: vec4u) -> PsTri {
    if (w.w == 0u) {
        return ps_empty_tri();
    }
    var lo = ps_frame.box_min.xyz;
    var ext = ps_frame.box_extent.xyz;
    if (ps_frame_counts.pack_count != 0u) {
        let k = min(w.w >> PS_ID_BITS, 15u);
        lo = ps_frame_counts.pack_min[k].xyz;
        ext = ps_frame_counts.pack_extent[k].xyz;
    }
    let bits = ps_frame.bits.xyz;
    return PsTri(
        ps_unpack_vertex(w.x, lo, ext, bits),
        ps_unpack_vertex(w.y, lo, ext, bits),
        ps_unpack_vertex(w.z, lo, ext, bits),
        w.w & PS_ID_MASK,
    );
}
