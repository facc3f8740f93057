// The back layer (--layers 2, docs/march.md): per texel the plane of the nearest
// back face behind the front surface that belongs to the front triangle's closed
// mesh (the back surface pass: camera-relative point, w = 1 where it exists, and
// normal facing the eye). With the front plane it bounds the solid along the
// pixel's ray: a ray point behind the front plane and in front of the back plane
// is inside the object, so the direction is occluded.
//! include "lib_ao.wgsl"

@group(0) @binding(22) var in_back_position: texture_2d<f32>;
@group(0) @binding(23) var in_back_normal: texture_2d<f32>;

// Whether camera-relative point x lies inside texel t's solid (positive-form
// tests: NaN is never inside). Both planes' normals face the eye.
fn ps_inside_solid(x: vec3f, t: vec2i) -> bool {
    let bp = textureLoad(in_back_position, t, 0);
    if (bp.w == 0.0) {
        return false;  // no back face of the same closed mesh: no thickness known
    }
    let fp = textureLoad(in_position, t, 0).xyz;
    let fn_ = textureLoad(in_normal, t, 0).xyz;
    let bn = textureLoad(in_back_normal, t, 0).xyz;
    return dot(fn_, x - fp) <= 0.0 && dot(bn, x - bp.xyz) > 0.0;
}
