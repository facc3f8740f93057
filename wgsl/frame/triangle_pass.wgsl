// Triangle pass (raster): vertex pulling from the mesh storage buffers; the
// fragment stage knows its triangle by @builtin(primitive_index) (WGSL has no
// geometry shader, which the thesis used to hand the three vertices to the
// fragment stage), fetches the three vertices and writes the triangle storage.
// With SMOOTH it also writes the interpolated corner normals (normals.py), the
// shading normal of the final picture's Lambert term only.
// With BACK it is the back layer's pass (--layers 2, docs/march.md): it keeps,
// per pixel, the nearest back face strictly behind the front layer's depth that
// belongs to the same closed mesh as the front layer's triangle (solids.py):
// with the front surface it bounds the solid along the pixel's ray.
// With BACK_KEY (--back-pass fused, 64-bit atomics) the front pass itself keeps
// the back layer's candidates: every back face of a closed mesh (in its mesh's
// winding) that covers a pixel centre takes part in a per-pixel atomic maximum
// of (depth bits, complement of the triangle index), whatever the depth test
// later decides; the surface pass keeps it where it lies strictly behind a
// closed mesh's front face (surface_pass.wgsl, FUSED_BACK).
// The fragment stage then has a side effect, so the depth test runs after it;
// what the pass writes to its targets is the same.
//! include "lib_frame.wgsl"
//! include "lib_mesh.wgsl"
//! include "lib_pack.wgsl"
//!if PRIMITIVE_INDEX
enable primitive_index;
//!endif
//!if BACK
//! include "storage_{STORAGE}.wgsl"

// Per triangle: 0 open mesh, else 2 (mesh + 1) + 1 if wound inward (solids.py).
@group(0) @binding(5) var<storage, read> ps_tri_solid: array<u32>;
@group(0) @binding(6) var ps_front_depth: texture_depth_2d;
//!endif
//!if BACK_KEY
// Per triangle: 0 open mesh, else 2 (mesh + 1) + 1 if wound inward (solids.py).
@group(0) @binding(5) var<storage, read> ps_tri_solid: array<u32>;
// Per render-grid pixel, cleared before the pass (the compute back pass's word).
@group(0) @binding(40) var<storage, read_write> ps_back_key: array<atomic<u64>>;
//!endif

//!if SMOOTH
// One octahedral-encoded unit normal per triangle corner (vertex_index order).
@group(0) @binding(4) var<storage, read> ps_corner_normals: array<u32>;

// Octahedral map back to the sphere (Cigolle et al. 2014, JCGT 3(2)).
fn ps_oct_decode(word: u32) -> vec3f {
    let p = unpack2x16snorm(word);
    var n = vec3f(p, 1.0 - abs(p.x) - abs(p.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}
//!endif

struct VsOut {
    @builtin(position) position: vec4f,
//!if !PRIMITIVE_INDEX
    // Fallback without the primitive-index feature: a non-indexed draw gives the
    // same id as vertex_index / 3, passed on flat.
    @location(0) @interpolate(flat) tri: u32,
//!endif
//!if SMOOTH
    @location(1) normal: vec3f,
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
//!if SMOOTH
    out.normal = vec3f(0.0, 0.0, 1.0);
    if (vi < arrayLength(&ps_corner_normals)) {
        out.normal = ps_oct_decode(ps_corner_normals[vi]);
    }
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
//!if SMOOTH
    @location(1) normal: vec3f,
//!endif
//!if FACING
    @builtin(position) frag: vec4f,
    @builtin(front_facing) front_facing: bool,
//!endif
}

//!if BACK
// Whether this fragment is the back layer's candidate: a back face (of its mesh's
// outward orientation) strictly behind the front layer, of the front's closed mesh.
fn back_candidate(f: FsIn) -> bool {
    let texel = vec2i(f.frag.xy);
    if (!(f.frag.z < textureLoad(ps_front_depth, texel, 0))) {
        return false;  // reverse-Z: behind is smaller; the front face itself is equal
    }
    let front = ps_load_id(texel);
    if (front == 0u) {
        return false;
    }
    let code = ps_tri_solid[triangle_index(f)];
    let flipped = (code & 1u) == 1u;
    return code != 0u && (code >> 1u) == (ps_tri_solid[front - 1u] >> 1u)
        && f.front_facing == flipped;
}
//!endif

//!if BACK_KEY
// A back face of a closed mesh (in its own winding) is a candidate of the back
// layer at this pixel centre; the nearest (reverse-Z: the largest depth) wins,
// at equal depth the lowest index, as in the compute back pass.
fn keep_back_candidate(f: FsIn) {
    let t = triangle_index(f);
    let code = ps_tri_solid[t];
    if (code == 0u || f.front_facing != ((code & 1u) == 1u)) {
        return;
    }
    let texel = vec2u(f.frag.xy);
//!if BACK_HALF
    // --back-resolution half: one back face per 2 x 2 block, at its first pixel
    if (((texel.x | texel.y) & 1u) != 0u) {
        return;
    }
    let i = (texel.y >> 1u) * ps_half_grid_size().x + (texel.x >> 1u);
//!else
    let i = texel.y * ps_frame.size.x + texel.x;
//!endif
    atomicMax(&ps_back_key[i], (u64(bitcast<u32>(f.frag.z)) << 32u) | u64(~t));
}
//!endif

//!if SMOOTH
// The interpolated corner normal, renormalized (w = 1: written).
fn shading_normal(f: FsIn) -> vec4f {
    let len = length(f.normal);
    return vec4f(select(vec3f(0.0, 0.0, 1.0), f.normal / len, len > 0.0), 1.0);
}
//!endif

fn triangle_index(f: FsIn) -> u32 {
//!if PRIMITIVE_INDEX
    return f.prim;
//!else
    return f.tri;
//!endif
}

//!if STORAGE_PACKED
struct PackedOut {
    @location(0) words: vec4u,
//!if SMOOTH
    @location(1) shading: vec4f,
//!endif
}

@fragment
fn fs_main(f: FsIn) -> PackedOut {
//!if BACK_KEY
    keep_back_candidate(f);
//!endif
//!if BACK
    if (!back_candidate(f)) {
        discard;
    }
//!endif
    let tri = ps_mesh_triangle(triangle_index(f));
    var out: PackedOut;
    out.words = ps_pack_triangle_in_box(tri);
//!if SMOOTH
    out.shading = shading_normal(f);
//!endif
    return out;
}
//!endif

//!if STORAGE_FLOAT
struct FloatOut {
    @location(0) v0: vec4f,
    @location(1) v1: vec4f,
    @location(2) v2: vec4f,
    @location(3) id: u32,
//!if SMOOTH
    @location(4) shading: vec4f,
//!endif
}

@fragment
fn fs_main(f: FsIn) -> FloatOut {
//!if BACK_KEY
    keep_back_candidate(f);
//!endif
//!if BACK
    if (!back_candidate(f)) {
        discard;
    }
//!endif
    let tri = ps_mesh_triangle(triangle_index(f));
    var out: FloatOut;
    out.v0 = vec4f(tri.v0, 1.0);
    out.v1 = vec4f(tri.v1, 1.0);
    out.v2 = vec4f(tri.v2, 1.0);
    out.id = tri.id;
//!if SMOOTH
    out.shading = shading_normal(f);
//!endif
    return out;
}
//!endif

//!if STORAGE_TRIANGLE_ID
struct IdOut {
    @location(0) id: u32,
//!if SMOOTH
    @location(1) shading: vec4f,
//!endif
}

@fragment
fn fs_main(f: FsIn) -> IdOut {
//!if BACK_KEY
    keep_back_candidate(f);
//!endif
//!if BACK
    if (!back_candidate(f)) {
        discard;
    }
//!endif
    var out: IdOut;
    out.id = triangle_index(f) + 1u;
//!if SMOOTH
    out.shading = shading_normal(f);
//!endif
    return out;
}
//!endif
