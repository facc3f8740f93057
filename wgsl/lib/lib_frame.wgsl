// The frame's numeric settings: one uniform buffer read by every pass.
//! include "structs.wgsl"

@group(0) @binding(0) var<uniform> ps_frame: FrameParams;

// The same buffer bound as read-only storage, for loop counts. lavapipe (Mesa
// 22.3) inlines uniform values that bound loops and recompiles the shader on
// every dispatch, leaking the old code (~380 KiB per AO dispatch, measured; see
// docs/reliability.md). Storage loads are not inlined.
@group(0) @binding(3) var<storage, read> ps_frame_counts: FrameParams;

// Secondary-ray origin offset along the normal at camera-relative point p: the
// error bound of the stored geometry (self_offset, from the CPU: quantization
// and float32 rounding of the scene) plus float32 rounding at |p| (a few ulp).
fn ps_origin_offset(p: vec3f) -> f32 {
    return ps_frame.self_offset + 4.0e-7 * max(abs(p.x), max(abs(p.y), abs(p.z)));
}
