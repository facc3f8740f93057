// The scene's mesh buffers (camera-relative float32 positions, uint32 indices),
// read by vertex pulling and by the triangle-id storage. A position is a vec4
// (w unused): one 16-byte load per vertex where three scalar loads, each with its
// own bounds check, were paid for 12 bytes.
//! include "lib_tri.wgsl"

@group(0) @binding(1) var<storage, read> ps_positions: array<vec4f>;
@group(0) @binding(2) var<storage, read> ps_indices: array<u32>;

fn ps_mesh_vertex(i: u32) -> vec3f {
    if (i >= arrayLength(&ps_positions)) {
        return vec3f(0.0);  // out of range reads a degenerate (never-hit) vertex
    }
    return ps_positions[i].xyz;
}

// Triangle `t` (0-based) with id t + 1, or the empty triangle if out of range.
fn ps_mesh_triangle(t: u32) -> PsTri {
    if (3u * t + 2u >= arrayLength(&ps_indices)) {
        return ps_empty_tri();
    }
    let i0 = ps_indices[3u * t];
    let i1 = ps_indices[3u * t + 1u];
    let i2 = ps_indices[3u * t + 2u];
    return PsTri(ps_mesh_vertex(i0), ps_mesh_vertex(i1), ps_mesh_vertex(i2), t + 1u);
}
