// The frame's numeric settings: one uniform buffer read by every pass.
//! include "structs.wgsl"

@group(0) @binding(0) var<uniform> ps_frame: FrameParams;

// The same buffer bound as read-only storage, for loop counts. lavapipe (Mesa
// 22.3) inlines uniform values that bound loops and recompiles the shader on
// every dispatch, leaking the old code (~380 KiB per AO dispatch, measured; see
// docs/reliability.md). Storage loads are not inlined: read loop counts and the
// values that branches depend on (the noise mode) from here.
@group(0) @binding(3) var<storage, read> ps_frame_counts: FrameParams;

// The guard band (--guard-band): the first passes render `guard` extra texels on
// every side (ps_frame.size is that render size, the projection widened to it);
// the AO, the blur, the accumulation and the image keep the image's own size
// and grid. A G-buffer texel of image pixel q is at q + guard.
fn ps_guard() -> vec2i {
    return vec2i(i32(ps_frame.guard), i32(ps_frame.guard));
}

fn ps_image_size() -> vec2u {
    return ps_frame.size - 2u * vec2u(ps_frame.guard);
}

// The AO's grid (--ao-resolution): the image's, or with AO_HALF one texel per 2 x 2
// block of it (the AO, its running mean and its blur; the upsample pass brings it to
// the image). The AO passes dispatch over it (the full grid's over the render grid).
fn ps_ao_size() -> vec2u {
//!if AO_HALF
    return (ps_image_size() + 1u) / 2u;
//!else
    return ps_image_size();
//!endif
}

// The render texel (G-buffer) of AO texel `t`: with AO_HALF its block's first pixel,
// where the AO passes march from and the blur and the upsample read the surface.
fn ps_ao_gbuffer_texel(t: vec2i) -> vec2i {
//!if AO_HALF
    return 2 * t + ps_guard();
//!else
    return t + ps_guard();
//!endif
}

// The blur's surface terms of a neighbour with normal and view depth `q` (xyz, w) for
// a pixel `p`: x = (dz / (sigma z))^2, its relative depth difference's, and
// y = max(0, n . n')^power; the blur's weight is exp(-(spatial) - x) y, the upsample's
// exp(-x) y (blur_pass.wgsl, upsample_pass.wgsl).
fn ps_surface_terms(p: vec4f, q: vec4f) -> vec2f {
    let dz = (q.w - p.w) / (ps_frame.blur_depth_sigma * p.w);
    let agree = dot(q.xyz, p.xyz);
    let power = ps_frame.blur_normal_power;
    // pow(0, y) is undefined in WGSL (exp2(y * log2(0))): handle 0 apart.
    let nw = select(select(0.0, pow(agree, power), agree > 0.0), 1.0, power == 0.0);
    return vec2f(dz * dz, nw);
}

// The back layer's grid with --back-resolution half: one cell per 2 x 2 block of
// the render grid (frame.FramePlan.back_size); the back passes' per-pixel words
// and the back layer's textures are on it.
fn ps_half_grid_size() -> vec2u {
    return (ps_frame.size + 1u) / 2u;
}

// Secondary-ray origin offset along the normal at camera-relative point p: the
// error bound of the stored geometry (self_offset, from the CPU: quantization
// and float32 rounding of the scene) plus float32 rounding at |p| (a few ulp).
fn ps_origin_offset(p: vec3f) -> f32 {
    return ps_frame.self_offset + ps_rounding_offset(p);
}

// float32 rounding at camera-relative point p (a few ulp), the part of every ray
// offset that the stored geometry's bound does not hold.
fn ps_rounding_offset(p: vec3f) -> f32 {
    return 4.0e-7 * max(abs(p.x), max(abs(p.y), abs(p.z)));
}

// With --packing-frame mesh (pack_count > 0, renderer.packing_boxes): the packing
// box of the triangle with id + 1 = `id`, the last box whose first triangle is at or
// below it. The pack (lib_pack.wgsl) and psrao's ray offset (lib_march.wgsl) search
// with it; the unpack reads the box from the id word instead.
fn ps_pack_box_of(id: u32) -> u32 {
    let count = min(ps_frame_counts.pack_count, 16u);
    var k = 0u;
    for (var i = 1u; i < count; i++) {
        if (id - 1u >= ps_frame_counts.pack_first[i >> 2u][i & 3u]) {
            k = i;
        }
    }
    return k;
}
