// Surface pass (compute): each pixel's surface point and geometric normal from
// its own stored triangle (lib_surface.wgsl). With RESOLVE (--store-pass
// resolve) it first writes the storage: the triangle pass stored only the
// triangle id, and here each pixel fetches its triangle from the mesh buffers
// once and writes the storage mode's textures (lib_store.wgsl), instead of every
// fragment the raster shades (overdraw, and on a CPU adapter the lanes of
// partly covered quads) doing it. The textures are the same word for word.
//! include "lib_surface.wgsl"
//!if RESOLVE
//! include "lib_store.wgsl"

@group(0) @binding(13) var ps_tri_id: texture_2d<u32>;
//!else
//! include "storage_{STORAGE}.wgsl"
//!endif

@group(0) @binding(20) var out_position: texture_storage_2d<rgba32float, write>;
@group(0) @binding(21) var out_normal: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_frame.size;
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
//!if RESOLVE
    let id = textureLoad(ps_tri_id, texel, 0).x;
    var tri = ps_empty_tri();
    if (id != 0u) {
        tri = ps_mesh_triangle(id - 1u);
    }
    let stored = ps_store_triangle(texel, tri);
//!else
    let stored = ps_load_triangle(texel);
//!endif
    let s = ps_surface(stored, gid.xy);
    textureStore(out_position, texel, s.position);
    textureStore(out_normal, texel, s.normal);
}
