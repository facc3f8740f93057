// Triangle storage "packed": one rgba32uint texel per pixel, one 32-bit word per
// vertex (k bits per axis, lib_pack.wgsl) and the triangle id + 1 in the fourth word.
//! include "lib_frame.wgsl"
//! include "lib_pack.wgsl"
//! include "lib_tri.wgsl"

@group(0) @binding(10) var ps_tri_packed: texture_2d<u32>;

fn ps_load_triangle(texel: vec2i) -> PsTri {
    return ps_unpack_triangle(textureLoad(ps_tri_packed, texel, 0));
}

// The triangle id + 1 alone (0: empty), for marches that test a triangle once.
fn ps_load_id(texel: vec2i) -> u32 {
    return textureLoad(ps_tri_packed, texel, 0).w & PS_ID_MASK;  // lib_pack.wgsl
}
