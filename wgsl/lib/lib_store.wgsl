// Writing a texel's triangle storage from compute: the surface passes with
// --store-pass resolve (the triangle pass wrote only the triangle id) and the
// compute back pass's resolve. Word for word what the triangle pass's fragment
// stage writes with --store-pass fragment, and all zero where no triangle is, as
// the raster's cleared targets. The id itself is the caller's: the raster wrote it.
//! include "lib_frame.wgsl"
//! include "lib_pack.wgsl"
//! include "lib_tri.wgsl"

//!if STORAGE_PACKED
@group(0) @binding(50) var out_packed: texture_storage_2d<rgba32uint, write>;
//!endif
//!if STORAGE_FLOAT
@group(0) @binding(50) var out_v0: texture_storage_2d<rgba32float, write>;
@group(0) @binding(51) var out_v1: texture_storage_2d<rgba32float, write>;
@group(0) @binding(52) var out_v2: texture_storage_2d<rgba32float, write>;
//!endif

// Stores `tri` (a mesh triangle, or the empty one) at `texel` and returns it as a
// later pass loads it: packed, quantized; float and triangle-id, itself.
fn ps_store_triangle(texel: vec2i, tri: PsTri) -> PsTri {
//!if STORAGE_PACKED
    var words = vec4u(0u);
    if (tri.id != 0u) {
        words = ps_pack_triangle(tri, ps_frame.box_min.xyz, ps_frame.box_inv_extent.xyz, ps_frame.bits.xyz);
    }
    textureStore(out_packed, texel, words);
    return ps_unpack_triangle(words);
//!else
//!if STORAGE_FLOAT
    let one = select(0.0, 1.0, tri.id != 0u);
    textureStore(out_v0, texel, vec4f(tri.v0, one));
    textureStore(out_v1, texel, vec4f(tri.v1, one));
    textureStore(out_v2, texel, vec4f(tri.v2, one));
//!endif
    return tri;
//!endif
}
