// The back layer's plane at a render texel (--layers 2 and 3: the compute back
// pass's resolve, the fused surface pass or the back surface pass wrote it): its
// camera-relative point (w != 0 where the texel has one) and its normal, facing
// the eye (w: its view depth).
// With BACK_HALF (--back-resolution half) the layer holds one plane per 2 x 2
// block of texels, found at the block's first texel, and a texel takes it only
// where it belongs to the texel's own closed mesh: the plane's w and the
// texel's position.w are then both 1 + the mesh's code (the surface pass and
// lib_store.wgsl write them so). Elsewhere (the block's back face is another
// object's, the texel is an open mesh's) the texel has no interval, as with
// one layer. The including pass declares in_position (lib_ao.wgsl, or its own).
@group(0) @binding(22) var in_back_position: texture_2d<f32>;
@group(0) @binding(23) var in_back_normal: texture_2d<f32>;

// The back layer's texel of render texel t (t >= 0).
fn ps_back_texel(t: vec2i) -> vec2i {
//!if BACK_HALF
    return t >> vec2u(1u);
//!else
    return t;
//!endif
}

//!if BACK_HALF
//! include "lib_patch.wgsl"

// How far (relative, in inverse view depth) a block's back plane may lie at a
// texel's centre from where it lies at the block's first texel's: a plane seen
// at a grazing angle, extended a texel, reaches far behind (or in front of) the
// solid it bounds (the thin pole's top cap at 128x96 darkened the wall: MAE
// 0.0050 -> 0.0101 without this bound).
const PS_BACK_HALF_REACH: f32 = 0.05;
//!endif

// The back plane's point at render texel t; w = 0 where t has none.
fn ps_back_point(t: vec2i) -> vec4f {
    let bp = textureLoad(in_back_position, ps_back_texel(t), 0);
//!if BACK_HALF
    if (bp.w != textureLoad(in_position, t, 0).w) {
        return vec4f(0.0);  // the block's back face is not of this texel's mesh
    }
    if (any((t & vec2i(1)) != vec2i(0))) {
        let bn = textureLoad(in_back_normal, ps_back_texel(t), 0);
        let iz = ps_plane_inv_depth(vec2f(t) + 0.5, bn.xyz, bp.xyz);
        let iz0 = 1.0 / bn.w;
        if (!(abs(iz - iz0) <= PS_BACK_HALF_REACH * iz0)) {
            return vec4f(0.0);  // grazing: the plane says little a texel away
        }
    }
//!endif
    return bp;
}

// The back plane's normal at render texel t (where ps_back_point has w != 0).
fn ps_back_normal(t: vec2i) -> vec4f {
    return textureLoad(in_back_normal, ps_back_texel(t), 0);
}
