// Depth pyramid, level l from level l - 1 (compute): a cell's bounds are the
// largest of its children's near inverse depths and the smallest of their far
// ones (hiz_base_pass.wgsl). Level 0 is
// the image padded to a multiple of the coarsest cell (passes/hiz.py), so every
// level halves exactly and cell c of level l covers level-0 texels
// [c 2^l, (c + 1) 2^l); the guard below only keeps a malformed size safe.
//! include "lib_math.wgsl"

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var dst: texture_storage_2d<rg32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let dst_size = textureDimensions(dst);
    if (gid.x >= dst_size.x || gid.y >= dst_size.y) {
        return;
    }
    let src_size = textureDimensions(src, 0);
    var near = 0.0;
    var far = PS_BIG;
    for (var k = 0u; k < 4u; k++) {
        let c = 2u * gid.xy + vec2u(k & 1u, k >> 1u);
        if (c.x < src_size.x && c.y < src_size.y) {
            let b = textureLoad(src, vec2i(c), 0).xy;
            near = max(near, b.x);
            far = min(far, b.y);
        }
    }
    textureStore(dst, vec2i(gid.xy), vec4f(near, far, 0.0, 0.0));
}
