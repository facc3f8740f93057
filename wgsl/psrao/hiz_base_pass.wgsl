// Depth pyramid, level 0 (compute): per texel, the patch (plane and mask,
// lib_patch.wgsl) in hiz_patch, and in the pyramid the bounds of the patch's
// inverse view depth over the whole footprint (ps_patch_bounds): (near, far) =
// (largest, smallest) 1/depth. The march reads the bounds at every level-0
// step (one rg32float fetch) and the patch only where it tests a texel. Bounds are (near, far) 1/depth: an empty cell is (0, BIG), which every ray
// skips; a patch a corner ray misses (grazing) gives (BIG, 0), which none does.
// Inverse depth keeps the march's tests free of divisions: a ray's 1/depth is
// affine along its screen segment, a plane's across the screen.
//! include "lib_frame.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_patch.wgsl"
//! include "storage_{STORAGE}.wgsl"

@group(0) @binding(20) var in_position: texture_2d<f32>;
@group(0) @binding(21) var in_normal: texture_2d<f32>;
@group(0) @binding(40) var out_hiz: texture_storage_2d<rg32float, write>;
@group(0) @binding(41) var out_patch: texture_storage_2d<rgba32float, write>;
//!if LAYERS
// The back layer's planes: where a texel holds a solid, the ray may be inside it
// anywhere down to the back face, so the far bound reaches the back plane.
//! include "lib_back.wgsl"
//!endif
//!if PEEL
//! include "lib_mesh.wgsl"
// The peel layer's triangle ids (--layers 3): the march tests a texel's peel
// triangle exactly where the ray is behind the texel's front plane, so, as for
// the stored triangle, a ray is behind the texel only when it is behind the
// whole peel triangle too.
@group(0) @binding(24) var in_peel_id: texture_2d<u32>;
//!endif

// The patch mask of a covered texel: which neighbours continue its plane, and
// which of those meet it in a ridge.
fn patch_mask(texel: vec2i, n: vec3f, p: vec3f, zc: f32) -> u32 {
    let size = ps_frame.size;
    var mask = PS_PATCH;
    for (var k = 0u; k < 4u; k++) {
        let off = ps_neighbour_offset(k);
        let q = texel + off;
        if (!ps_in_bounds(q, size)) {
            continue;
        }
        let qpos = textureLoad(in_position, q, 0);
        if (qpos.w == 0.0) {
            continue;
        }
        let qnz = textureLoad(in_normal, q, 0);
        // the shared edge's midpoint: integers and halves, exact in both texels
        let m = vec2f(texel) + 0.5 + 0.5 * vec2f(off);
        let za = ps_plane_depth(m, n, p);
        let zb = ps_plane_depth(m, qnz.xyz, qpos.xyz);
        if (ps_edge_continues(za, zc, zb, qnz.w)) {
            mask |= 1u << k;
            if (ps_convex_joint(p, n, qpos.xyz, qnz.xyz)) {
                mask |= 1u << (PS_CONVEX_SHIFT + k);
            }
        }
    }
    return mask;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    // The first dispatch into a texture covers the padded level 0, later ones the
    // image's workgroups (passes/hiz.py, base_groups): texels beyond the image are
    // empty cells.
    let padded = textureDimensions(out_hiz);
    if (gid.x >= padded.x || gid.y >= padded.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    if (!ps_in_bounds(texel, ps_frame.size)) {
        textureStore(out_hiz, texel, vec4f(0.0, PS_BIG, 0.0, 0.0));
        return;
    }
    let pos = textureLoad(in_position, texel, 0);
    if (pos.w == 0.0) {
        textureStore(out_hiz, texel, vec4f(0.0, PS_BIG, 0.0, 0.0));
        textureStore(out_patch, texel, vec4f(0.0));  // mask 0: no patch
        return;
    }
    let nz = textureLoad(in_normal, texel, 0);
    let mask = patch_mask(texel, nz.xyz, pos.xyz, nz.w);
    let packed = ps_patch_pack(nz.xyz, dot(nz.xyz, pos.xyz), mask);
    textureStore(out_patch, texel, packed);
    // bounds of the plane as the march decodes it, so the two agree
    let pt = ps_patch_unpack(packed);
    var bounds = ps_patch_bounds(texel, pt.n, pt.d);
    // The exact test of the stored triangle reaches beyond the footprint (a large
    // triangle's hidden part), so a ray is behind the texel only when it is behind
    // the whole triangle: the far bound reaches its deepest vertex.
    let tri = ps_load_triangle(texel);
    let wv = vec3f(
        (ps_frame.view_proj * vec4f(tri.v0, 1.0)).w,
        (ps_frame.view_proj * vec4f(tri.v1, 1.0)).w,
        (ps_frame.view_proj * vec4f(tri.v2, 1.0)).w,
    );
    var w_far = max(wv.x, max(wv.y, wv.z));
//!if PEEL
    let peel = textureLoad(in_peel_id, texel, 0).x;
    if (peel != 0u) {
        let hidden = ps_mesh_triangle(peel - 1u);
        w_far = max(w_far, (ps_frame.view_proj * vec4f(hidden.v0, 1.0)).w);
        w_far = max(w_far, (ps_frame.view_proj * vec4f(hidden.v1, 1.0)).w);
        w_far = max(w_far, (ps_frame.view_proj * vec4f(hidden.v2, 1.0)).w);
    }
//!endif
    if (w_far > 0.0) {
        bounds.y = min(bounds.y, (1.0 / w_far) * (1.0 - PS_HIZ_MARGIN));
    }
//!if LAYERS
    let bp = ps_back_point(texel);
    if (bp.w != 0.0) {
        let bn = ps_back_normal(texel).xyz;
        bounds.y = min(bounds.y, ps_patch_bounds(texel, bn, dot(bn, bp.xyz)).y);
    }
//!endif
    textureStore(out_hiz, texel, vec4f(bounds, 0.0, 0.0));
}
