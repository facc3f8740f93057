// The closed front surface of the hierarchical march (docs/march.md): each
// covered texel holds a patch, the plane of its stored triangle (the surface
// pass's point and normal) within the texel's pixel frustum. Where neighbouring
// texels see one smooth surface their patches meet at the shared edge, so a ray
// that crosses the visible surface crosses a patch at any tessellation. At a
// depth discontinuity (a silhouette) the patch stops at the pixel centre on that
// side: the stored triangle is known to cover the centre, not the texel, so the
// patch never reaches past the true silhouette (it would grow thin occluders).
//! include "lib_frame.wgsl"
//! include "lib_math.wgsl"

// Bits of a texel's patch mask: the neighbour across that edge continues this
// texel's surface. PS_PATCH: the texel is covered.
const PS_EDGE_LEFT: u32 = 1u;  // -x
const PS_EDGE_RIGHT: u32 = 2u;  // +x
const PS_EDGE_UP: u32 = 4u;  // -y (rows grow downwards)
const PS_EDGE_DOWN: u32 = 8u;  // +y
const PS_PATCH: u32 = 16u;
// Bits 5..8: the edge of bit k >> 5 (left, right, up, down) continues into a
// convex edge, a ridge towards the eye (ps_convex_joint).
const PS_CONVEX_SHIFT: u32 = 5u;

// Whether the continuing neighbours with centre points pa, pb and normals na,
// nb (facing the eye) meet in a ridge: each centre lies behind the other's
// plane. Symmetric in the two, bit for bit (the same two products either way).
fn ps_convex_joint(pa: vec3f, na: vec3f, pb: vec3f, nb: vec3f) -> bool {
    return dot(nb, pa) < dot(nb, pb) && dot(na, pb) < dot(na, pa);
}

// Offset of the neighbour across edge k (the bit index of PS_EDGE_*: left,
// right, up, down).
fn ps_neighbour_offset(k: u32) -> vec2i {
    return select(select(select(vec2i(0, 1), vec2i(0, -1), k == 2u), vec2i(1, 0), k == 1u), vec2i(-1, 0), k == 0u);
}

// Relative margin of the pyramid's (inverse) depth bounds: float32 rounding of
// the depths here and of the ray's depth in the march is a few ulp (2^-23
// relative); 2^-16 keeps every skip conservative with a wide safety factor.
const PS_HIZ_MARGIN: f32 = 1.52587890625e-5;

// Relative depth step that still counts as continuous on a plane facing the
// camera (where the slope term below is ~0): float32 and packed-storage noise.
const PS_EDGE_REL: f32 = 9.765625e-4;  // 2^-10

// Inverse view depth (1 / distance along the forward axis) of the plane through
// p with normal n, seen along the eye ray through the continuous pixel point px;
// <= 0 when that ray is parallel to the plane or meets it behind the eye. The
// eye ray's direction is taken with a forward component of 1, so the ray
// parameter is the view depth itself (the same quantity as clip w); the inverse
// depth of a plane is affine in screen space, which the pyramid relies on.
fn ps_plane_inv_depth(px: vec2f, n: vec3f, p: vec3f) -> f32 {
    let size = vec2f(ps_frame.size);
    let ndc = vec2f(px.x / size.x * 2.0 - 1.0, 1.0 - px.y / size.y * 2.0);
    let dir = ndc.x * ps_frame.ray_x.xyz + ndc.y * ps_frame.ray_y.xyz + ps_frame.ray_z.xyz;
    let iz = dot(n, dir) / dot(n, p);
    return select(-1.0, iz, ps_is_finite(iz));
}

// View depth of the same plane at px, or -1 where the eye ray misses it.
fn ps_plane_depth(px: vec2f, n: vec3f, p: vec3f) -> f32 {
    let iz = ps_plane_inv_depth(px, n, p);
    let z = 1.0 / iz;
    return select(-1.0, z, iz > 0.0 && ps_is_finite(z));
}

// Whether two neighbouring texels' planes continue each other across their
// shared edge (edge midpoint m). Each plane's depth is evaluated at m; they
// must agree to within how much the planes themselves change from their
// texel centres to m (their slope across half a texel, so steep but continuous
// surfaces at grazing angles pass, where a fixed fraction of depth rejects
// them: issue 10's prototype), plus a small relative term for planes facing
// the camera. Symmetric in the two texels, bit for bit, so both sides of an
// edge agree.
fn ps_edge_continues(za_m: f32, za_c: f32, zb_m: f32, zb_c: f32) -> bool {
    if (!(za_m > 0.0 && zb_m > 0.0)) {
        return false;
    }
    let tol = (abs(za_m - za_c) + abs(zb_m - zb_c)) + PS_EDGE_REL * (za_c + zb_c);
    return abs(za_m - zb_m) <= tol;
}

// A texel's patch as the depth-pyramid pass stores it (hiz_patch, one
// rgba32float texel, so the march fetches one texel per visited texel): the
// plane's unit normal (facing the eye) octahedron-encoded (Cigolle, Donow,
// Evangelakos, Mara, McGuire, Meyer 2014, "A Survey of Efficient
// Representations for Independent Unit Vectors", JCGT 3(2)), the plane offset
// d = n . p (< 0: the eye is in front), and the mask as a small integer (exact
// in float32; a bit pattern could be flushed as a denormal).
struct PsPatch {
    n: vec3f,
    d: f32,
    mask: u32,
}

fn ps_sign_not_zero(v: vec2f) -> vec2f {
    return select(vec2f(-1.0), vec2f(1.0), v >= vec2f(0.0));
}

fn ps_oct_encode(n: vec3f) -> vec2f {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return select(p, (1.0 - abs(p.yx)) * ps_sign_not_zero(p), n.z < 0.0);
}

fn ps_oct_decode(e: vec2f) -> vec3f {
    var v = vec3f(e, 1.0 - abs(e.x) - abs(e.y));
    if (v.z < 0.0) {
        v = vec3f((1.0 - abs(v.yx)) * ps_sign_not_zero(v.xy), v.z);
    }
    return normalize(v);
}

fn ps_patch_pack(n: vec3f, d: f32, mask: u32) -> vec4f {
    return vec4f(ps_oct_encode(n), d, f32(mask));
}

fn ps_patch_unpack(v: vec4f) -> PsPatch {
    return PsPatch(ps_oct_decode(v.xy), v.z, u32(v.w));
}

// Bounds (near, far) = (largest, smallest) inverse view depth of the plane
// n . x = d over texel t's footprint, widened by PS_HIZ_MARGIN; (BIG, 0), which
// no ray skips, where a corner's eye ray misses the plane (grazing). The
// inverse depth n . dir(px) / d is affine in px (lib_patch's eye rays have a
// forward component of 1), so its range over the square is the centre value
// plus or minus half the sum of the absolute gradients.
fn ps_patch_bounds(t: vec2i, n: vec3f, d: f32) -> vec2f {
    let size = vec2f(ps_frame.size);
    let c = vec2f(t) + 0.5;
    let ndc = vec2f(c.x / size.x * 2.0 - 1.0, 1.0 - c.y / size.y * 2.0);
    let nx = dot(n, ps_frame.ray_x.xyz);
    let ny = dot(n, ps_frame.ray_y.xyz);
    let ic = (ndc.x * nx + ndc.y * ny + dot(n, ps_frame.ray_z.xyz)) / d;
    let e = (abs(nx) / size.x + abs(ny) / size.y) / abs(d);  // half of 2/W |n.rx| + 2/H |n.ry|
    let near = (ic + e) * (1.0 + PS_HIZ_MARGIN);
    let far = (ic - e) * (1.0 - PS_HIZ_MARGIN);
    if (far > 0.0 && ps_is_finite(near)) {
        return vec2f(min(near, PS_BIG), far);
    }
    return vec2f(PS_BIG, 0.0);
}
