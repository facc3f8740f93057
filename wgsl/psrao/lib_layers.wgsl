// The back layer (--layers 2, docs/march.md): per texel the plane of the nearest
// back face behind the front surface that belongs to the front triangle's closed
// mesh (the back surface pass: camera-relative point, w = 1 where it exists, and
// normal facing the eye). With the front plane it bounds the solid along the
// pixel's ray: a ray point behind the front plane and in front of the back plane
// is inside the object, so the direction is occluded.
//! include "lib_ao.wgsl"
//! include "lib_back.wgsl"

// Camera-relative point x lies inside texel t's solid when it is behind the
// front plane of the texel's stored triangle v0 v1 v2 (ps_behind_front: the
// march has fetched it, and its plane is the one the surface pass put the
// texel's point on, so the test needs no G-buffer fetch) and in front of its
// back plane (ps_inside_back, read only behind the front one). Strict,
// positive-form tests: NaN and a degenerate triangle are never inside.

// Behind the front plane: on the side of the triangle's plane away from the eye
// (the origin).
fn ps_behind_front(x: vec3f, v0: vec3f, v1: vec3f, v2: vec3f) -> bool {
    let nf = cross(v1 - v0, v2 - v0);
    let side = dot(nf, x - v0);
    return side * dot(nf, v0) > 0.0;
}

// In front of texel t's back plane, where the texel has one.
fn ps_inside_back(x: vec3f, t: vec2i) -> bool {
    let bp = ps_back_point(t);
    if (bp.w == 0.0) {
        return false;  // no back face of the same closed mesh: no thickness known
    }
    let bn = ps_back_normal(t).xyz;
    return dot(bn, x - bp.xyz) > 0.0;
}

//!if PEEL
//! include "lib_intersect.wgsl"
//! include "lib_mesh.wgsl"

// The peel layer (--layers 3): per texel the id + 1 of the nearest triangle behind
// its solid (back_layer_pass.wgsl, PEEL), 0: none.
@group(0) @binding(24) var in_peel_id: texture_2d<u32>;

// Where a ray o + t w (t in (0, r]) that passes behind texel t's solid hits what lies
// behind it there: the texel's peel triangle, tested exactly against the mesh once per
// triangle along the direction (*last: the last one tested). -1: no hit.
fn ps_peel_hit(o: vec3f, w: vec3f, r: f32, t: vec2i, own_id: u32, last: ptr<function, u32>) -> f32 {
    let peel = textureLoad(in_peel_id, t, 0).x;
    if (peel == 0u || peel == *last || peel == own_id) {
        return -1.0;
    }
    *last = peel;
    let hidden = ps_mesh_triangle(peel - 1u);
    return ps_intersect_triangle(o, w, hidden.v0, hidden.v1, hidden.v2, r);
}
//!endif
