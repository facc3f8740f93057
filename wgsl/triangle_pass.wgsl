// Triangle pass (raster): vertex pulling from the mesh storage buffers; the
// fragment stage knows its triangle by @builtin(primitive_index) (WGSL has no
// geometry shader, which the thesis used to hand the three vertices to the
// fragment stage), fetches the three vertices and writes the triangle storage.
//! include "lib_frame.wgsl"
//! include "lib_mesh.wgsl"
//! include "lib_pack.wgsl"
//!if PRIMITIVE_INDEX
enable primitive_index;
//!endif

struct VsOut {
    @builtin(position) position: vec4f,
//!if !PRIMITIVE_INDEX
    // Fallback without the primitive-index feature: a non-indexed draw gives the
    // same id as vertex_index / 3, passed on flat.
    @location(0) @interpolate(flat) tri: u32,
//!endif
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VsOut {
    var out: VsOut;
    var p = vec3f(0.0);
    if (vi < arrayLength(&ps_indices)) {
        p = ps_mesh_vertex(ps_indices[vi]);
    }
    out.position = ps_frame.view_proj * vec4f(p, 1.0);
//!if !PRIMITIVE_INDEX
    out.tri = vi / 3u;
//!endif
    return out;
}

// What the fragment stage needs to know its triangle.
struct FsIn {
//!if PRIMITIVE_INDEX
    @builtin(primitive_index) prim: u32,
//!else
    @location(0) @interpolate(flat) tri: u32,
//!endif
}

fn triangle_index(f: FsIn) -> u32 {
//!if PRIMITIVE_INDEX
    return f.prim;
//!else
    return f.tri;
//!endif
}

//!if STORAGE_PACKED
@fragment
fn fs_main(f: FsIn) -> @location(0) vec4u {
    let tri = ps_mesh_triangle(triangle_index(f));
    let lo = ps_frame.box_min.xyz;
    let inv = ps_frame.box_inv_extent.xyz;
    let bits = ps_frame.bits.xyz;
    return vec4u(
        ps_pack_vertex(tri.v0, lo, inv, bits),
        ps_pack_vertex(tri.v1, lo, inv, bits),
        ps_pack_vertex(tri.v2, lo, inv, bits),
        tri.id,
    );
}
//!endif

//!if STORAGE_FLOAT
struct FloatOut {
    @location(0) v0: vec4f,
    @location(1) v1: vec4f,
    @location(2) v2: vec4f,
    @location(3) id: u32,
}

@fragment
fn fs_main(f: FsIn) -> FloatOut {
    let tri = ps_mesh_triangle(triangle_index(f));
    return FloatOut(vec4f(tri.v0, 1.0), vec4f(tri.v1, 1.0), vec4f(tri.v2, 1.0), tri.id);
}
//!endif

//!if STORAGE_TRIANGLE_ID
@fragment
fn fs_main(f: FsIn) -> @location(0) u32 {
    return triangle_index(f) + 1u;
}
//!endif
