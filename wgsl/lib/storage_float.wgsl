// Triangle storage "float": three rgba32float textures (one per vertex, camera-
// relative float32) and an r32uint texture with the triangle id + 1.
//! include "lib_tri.wgsl"

@group(0) @binding(10) var ps_tri_v0: texture_2d<f32>;
@group(0) @binding(11) var ps_tri_v1: texture_2d<f32>;
@group(0) @binding(12) var ps_tri_v2: texture_2d<f32>;
@group(0) @binding(13) var ps_tri_id: texture_2d<u32>;

fn ps_load_triangle(texel: vec2i) -> PsTri {
    let id = textureLoad(ps_tri_id, texel, 0).x;
    if (id == 0u) {
        return ps_empty_tri();
    }
    return PsTri(
        textureLoad(ps_tri_v0, texel, 0).xyz,
        textureLoad(ps_tri_v1, texel, 0).xyz,
        textureLoad(ps_tri_v2, texel, 0).xyz,
        id,
    );
}

// The triangle id + 1 alone (0: empty), for marches that test a triangle once.
fn ps_load_id(texel: vec2i) -> u32 {
    return textureLoad(ps_tri_id, texel, 0).x;
}
