// Surface pass (compute): each pixel's surface point and geometric normal from
// its own stored triangle (lib_surface.wgsl). With RESOLVE (--store-pass
// resolve) it first writes the storage: the triangle pass stored only the
// triangle id, and here each pixel fetches its triangle from the mesh buffers
// once and writes the storage mode's textures (lib_store.wgsl), instead of every
// fragment the raster shades (overdraw, and on a CPU adapter the lanes of
// partly covered quads) doing it. The textures are the same word for word.
// With FUSED_BACK (--back-pass fused) it also resolves the back layer, whose
// candidates the triangle pass's fragment stage kept (triangle_pass.wgsl,
// BACK_KEY): the nearest back face of any closed mesh at the pixel centre,
// kept where the front layer's triangle F is a closed mesh's front face and the
// candidate B lies strictly behind it. The ray is then inside F's mesh from F
// until its first exit, which is no nearer than B: [F, B] is solid. Where F is
// itself a back face (the eye inside a mesh), B is F, at F's depth: no
// interval; an open mesh has none. Written as the compute back pass writes it:
// the storage, the id apart, and the plane.
//! include "lib_surface.wgsl"
//!if RESOLVE
//! include "lib_store.wgsl"

@group(0) @binding(13) var ps_tri_id: texture_2d<u32>;
//!else
//! include "storage_{STORAGE}.wgsl"
//!endif

@group(0) @binding(20) var out_position: texture_storage_2d<rgba32float, write>;
@group(0) @binding(21) var out_normal: texture_storage_2d<rgba32float, write>;

//!if FUSED_BACK
//! include "lib_store.wgsl"
// Per triangle: 0 open mesh, else 2 (mesh + 1) + 1 if wound inward (solids.py).
@group(0) @binding(5) var<storage, read> ps_tri_solid: array<u32>;
@group(0) @binding(6) var ps_front_depth: texture_depth_2d;
// Per render-grid pixel: the nearest candidate's depth bits and index complement.
@group(0) @binding(40) var<storage, read_write> ps_back_key: array<atomic<u64>>;

fn resolve_back(texel: vec2i, pixel: vec2u, front_id: u32) {
//!if BACK_HALF
    // one back face per 2 x 2 block, kept at its first pixel (triangle_pass.wgsl)
    if (((pixel.x | pixel.y) & 1u) != 0u) {
        return;
    }
    let cell = pixel >> vec2u(1u);
    let key = atomicLoad(&ps_back_key[cell.y * ps_half_grid_size().x + cell.x]);
//!else
    let key = atomicLoad(&ps_back_key[pixel.y * ps_frame.size.x + pixel.x]);
//!endif
    let z = bitcast<f32>(u32(key >> 32u));
    var tri = ps_empty_tri();
    if (key != u64(0u) && front_id != 0u && ps_tri_solid[front_id - 1u] != 0u
        && z < textureLoad(ps_front_depth, texel, 0)) {
        tri = ps_mesh_triangle(~u32(key & u64(0xffffffffu)));
    }
//!if BACK_HALF
    ps_store_back_layer(vec2i(cell), pixel, tri);
//!else
    ps_store_back_layer(texel, pixel, tri);
//!endif
}
//!endif
//!if BACK_HALF
//!if !FUSED_BACK
// Per triangle: 0 open mesh, else 2 (mesh + 1) + 1 if wound inward (solids.py).
@group(0) @binding(5) var<storage, read> ps_tri_solid: array<u32>;
//!endif
//!endif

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
    var s = ps_surface(stored, gid.xy);
//!if BACK_HALF
    // The texel's mesh tag (--back-resolution half, lib_back.wgsl): 1 + its closed
    // mesh's code, 1 for an open mesh; covered texels keep w >= 1.
    if (stored.id != 0u && s.position.w != 0.0) {
        s.position.w = ps_mesh_tag(stored.id);
    }
//!endif
    textureStore(out_position, texel, s.position);
    textureStore(out_normal, texel, s.normal);
//!if FUSED_BACK
    resolve_back(texel, gid.xy, stored.id);
//!endif
}
