// Writing a texel's triangle storage from compute: the surface passes with
// --store-pass resolve (the triangle pass wrote only the triangle id) and the
// compute back pass's resolve. Word for word what the triangle pass's fragment
// stage writes with --store-pass fragment, and all zero where no triangle is, as
// the raster's cleared targets. The id itself is the caller's: the raster wrote it.
// With STORE_BACK also the back layer: ps_store_back_layer writes its storage,
// id and plane (the compute back pass's resolve, and the surface pass that
// resolves the fused back pass's candidates, FUSED_BACK).
//! include "lib_frame.wgsl"
//! include "lib_pack.wgsl"
//! include "lib_tri.wgsl"

//!if STORAGE_PACKED
@group(0) @binding(50) var out_packed: texture_storage_2d<rgba32uint, write>;
//!if STORE_BACK
@group(0) @binding(56) var out_back_packed: texture_storage_2d<rgba32uint, write>;
//!endif
//!endif
//!if STORAGE_FLOAT
@group(0) @binding(50) var out_v0: texture_storage_2d<rgba32float, write>;
@group(0) @binding(51) var out_v1: texture_storage_2d<rgba32float, write>;
@group(0) @binding(52) var out_v2: texture_storage_2d<rgba32float, write>;
//!if STORE_BACK
@group(0) @binding(56) var out_back_v0: texture_storage_2d<rgba32float, write>;
@group(0) @binding(57) var out_back_v1: texture_storage_2d<rgba32float, write>;
@group(0) @binding(58) var out_back_v2: texture_storage_2d<rgba32float, write>;
//!endif
//!endif
//!if STORE_BACK
//! include "lib_surface.wgsl"
//!if !STORAGE_PACKED
@group(0) @binding(53) var out_back_id: texture_storage_2d<r32uint, write>;
//!endif
@group(0) @binding(54) var out_back_position: texture_storage_2d<rgba32float, write>;
@group(0) @binding(55) var out_back_normal: texture_storage_2d<rgba32float, write>;
//!endif

// The packed storage's words of `tri`: zero for the empty triangle.
fn ps_stored_words(tri: PsTri) -> vec4u {
    if (tri.id == 0u) {
        return vec4u(0u);
    }
    return ps_pack_triangle_in_box(tri);
}

// A float storage texel of vertex v: w = 1 where a triangle is, all zero where none.
fn ps_stored_vertex(tri: PsTri, v: vec3f) -> vec4f {
    return select(vec4f(0.0), vec4f(v, 1.0), tri.id != 0u);
}

// Stores `tri` (a mesh triangle, or the empty one) at `texel` and returns it as a
// later pass loads it: packed, quantized; float and triangle-id, itself.
fn ps_store_triangle(texel: vec2i, tri: PsTri) -> PsTri {
//!if STORAGE_PACKED
    let words = ps_stored_words(tri);
    textureStore(out_packed, texel, words);
    return ps_unpack_triangle(words);
//!else
//!if STORAGE_FLOAT
    textureStore(out_v0, texel, ps_stored_vertex(tri, tri.v0));
    textureStore(out_v1, texel, ps_stored_vertex(tri, tri.v1));
    textureStore(out_v2, texel, ps_stored_vertex(tri, tri.v2));
//!endif
    return tri;
//!endif
}

//!if STORE_BACK
// The same for the back layer's storage.
fn ps_store_back_triangle(texel: vec2i, tri: PsTri) -> PsTri {
//!if STORAGE_PACKED
    let words = ps_stored_words(tri);
    textureStore(out_back_packed, texel, words);
    return ps_unpack_triangle(words);
//!else
//!if STORAGE_FLOAT
    textureStore(out_back_v0, texel, ps_stored_vertex(tri, tri.v0));
    textureStore(out_back_v1, texel, ps_stored_vertex(tri, tri.v1));
    textureStore(out_back_v2, texel, ps_stored_vertex(tri, tri.v2));
//!endif
    return tri;
//!endif
}

// The back layer at `texel` (render-grid `pixel`): `tri` (a mesh triangle, or the
// empty one) stored, its id where the storage keeps it apart, and its plane from
// the triangle as stored (lib_surface.wgsl), as the back surface pass computes it.
// With BACK_HALF (one plane per 2 x 2 block, lib_back.wgsl) the plane's w is 1 +
// its mesh's code (the caller's ps_tri_solid), which a texel's own must match.
fn ps_store_back_layer(texel: vec2i, pixel: vec2u, tri: PsTri) {
    let stored = ps_store_back_triangle(texel, tri);
//!if !STORAGE_PACKED
    textureStore(out_back_id, texel, vec4u(tri.id));
//!endif
    var plane = ps_surface(stored, pixel);
//!if BACK_HALF
    if (tri.id != 0u && plane.position.w != 0.0) {
        plane.position.w = ps_mesh_tag(tri.id);
    }
//!endif
    textureStore(out_back_position, texel, plane.position);
    textureStore(out_back_normal, texel, plane.normal);
}
//!endif
