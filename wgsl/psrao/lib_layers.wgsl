// The back layer (--layers 2, docs/march.md): per texel the plane of the nearest
// back face behind the front surface that belongs to the front triangle's closed
// mesh (the back surface pass: camera-relative point, w = 1 where it exists, and
// normal facing the eye). With the front plane it bounds the solid along the
// pixel's ray: a ray point behind the front plane and in front of the back plane
// is inside the object, so the direction is occluded.
//! include "lib_ao.wgsl"

@group(0) @binding(22) var in_back_position: texture_2d<f32>;
@group(0) @binding(23) var in_back_normal: texture_2d<f32>;

// Whether camera-relative point x lies inside texel t's solid, whose front
// surface is the texel's stored triangle v0 v1 v2 (the march has fetched it: its
// plane is the one the surface pass put the texel's point on, so the front test
// needs no G-buffer fetch, and the back layer is read only behind it). Strict,
// positive-form tests: NaN and a degenerate triangle are never inside.
fn ps_inside_solid(x: vec3f, t: vec2i, v0: vec3f, v1: vec3f, v2: vec3f) -> bool {
    let nf = cross(v1 - v0, v2 - v0);
    let side = dot(nf, x - v0);
    // behind the front plane: on the side away from the eye (the origin)
    if (!(side * dot(nf, v0) > 0.0)) {
        return false;
    }
    let bp = textureLoad(in_back_position, t, 0);
    if (bp.w == 0.0) {
        return false;  // no back face of the same closed mesh: no thickness known
    }
    let bn = textureLoad(in_back_normal, t, 0).xyz;
    return dot(bn, x - bp.xyz) > 0.0;
}
