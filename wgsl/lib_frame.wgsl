// The frame's numeric settings: one uniform buffer read by every pass.
//! include "structs.wgsl"

@group(0) @binding(0) var<uniform> ps_frame: FrameParams;
