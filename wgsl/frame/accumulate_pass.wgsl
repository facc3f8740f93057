// Accumulate pass (compute): the running mean of the AO over frames, taken
// before the blur. Frame k (frame_index) adds this frame's AO to the running sum
// (frame 0 starts it) and writes the mean sum / (k + 1). A sum, not an
// incremental mean: N frames of S directions whose AO values are multiples of
// 1/S add up exactly, so their mean is the AO of N * S directions in one frame.
//! include "lib_frame.wgsl"

@group(0) @binding(30) var in_ao: texture_2d<f32>;
@group(0) @binding(34) var ao_sum: texture_storage_2d<r32float, read_write>;
@group(0) @binding(35) var out_mean: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_ao_size();  // the AO's grid
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    let k = ps_frame.frame_index;
    var sum = textureLoad(in_ao, texel, 0).x;
    if (k > 0u) {
        sum += textureLoad(ao_sum, texel).x;
    }
    textureStore(ao_sum, texel, vec4f(sum));
    textureStore(out_mean, texel, vec4f(sum / f32(k + 1u)));
}
