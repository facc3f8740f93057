// Triangle storage "triangle-id": a visibility buffer, one r32uint per pixel
// (triangle index + 1); the vertices come from the mesh buffers. Exact geometry
// at 4 bytes per pixel.
//! include "lib_mesh.wgsl"

@group(0) @binding(13) var ps_tri_id: texture_2d<u32>;

fn ps_load_triangle(texel: vec2i) -> PsTri {
    let id = textureLoad(ps_tri_id, texel, 0).x;
    if (id == 0u) {
        return ps_empty_tri();
    }
    return ps_mesh_triangle(id - 1u);
}

// The triangle id + 1 alone (0: empty), for marches that test a triangle once.
fn ps_load_id(texel: vec2i) -> u32 {
    return textureLoad(ps_tri_id, texel, 0).x;
}
