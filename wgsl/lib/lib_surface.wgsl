// A pixel's surface point and geometric normal from its stored triangle (the
// surface pass, and the compute back pass for the back layer's planes). The
// camera ray (origin = eye = 0 in camera-relative space) is intersected with the
// plane of the stored, possibly quantized, triangle, so the shading point lies
// exactly on the geometry the secondary rays are tested against (robustness.md,
// "Self-intersection").
//! include "lib_frame.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_mesh.wgsl"

//!if BACK_HALF
// A texel's mesh tag with --back-resolution half, in position.w and the back
// plane's w (lib_back.wgsl compares them): 1 + the closed-mesh code of triangle
// id (the including pass's ps_tri_solid; 1 for an open mesh).
fn ps_mesh_tag(id: u32) -> f32 {
    return 1.0 + f32(ps_tri_solid[id - 1u] >> 1u);
}
//!endif

struct PsSurface {
    position: vec4f,  // w = 1: the pixel centre sees geometry
    normal: vec4f,  // w = view depth (distance along the forward axis)
}

fn ps_surface(tri: PsTri, pixel: vec2u) -> PsSurface {
    let size = ps_frame.size;
    var out = PsSurface(vec4f(0.0), vec4f(0.0));
    if (tri.id != 0u) {
        let d = ps_camera_dir(vec2f(pixel) + 0.5, vec2f(size), ps_frame.ray_x.xyz, ps_frame.ray_y.xyz, ps_frame.ray_z.xyz);
        var t = ps_intersect_plane(vec3f(0.0), d, tri.v0, tri.v1, tri.v2);
        var n = ps_triangle_normal(tri.v0, tri.v1, tri.v2);
        if (!(t > 0.0)) {
            // The stored triangle is degenerate (all vertices in one quantization
            // cell, say) or seen edge-on: fall back to the exact mesh triangle.
            let exact = ps_mesh_triangle(tri.id - 1u);
            t = ps_intersect_plane(vec3f(0.0), d, exact.v0, exact.v1, exact.v2);
            n = ps_triangle_normal(exact.v0, exact.v1, exact.v2);
        }
        if (t > 0.0) {
            n = select(n, -n, dot(n, d) > 0.0);  // face the camera
            out.position = vec4f(d * t, 1.0);
            out.normal = vec4f(n, t * dot(d, ps_frame.ray_z.xyz));
        }
    }
    return out;
}
