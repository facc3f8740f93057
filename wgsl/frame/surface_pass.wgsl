// Surface pass (compute): each pixel's surface point and geometric normal from
// its own stored triangle (lib_surface.wgsl).
//! include "lib_surface.wgsl"
//! include "storage_{STORAGE}.wgsl"

@group(0) @binding(20) var out_position: texture_storage_2d<rgba32float, write>;
@group(0) @binding(21) var out_normal: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_frame.size;
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    let s = ps_surface(ps_load_triangle(texel), gid.xy);
    textureStore(out_position, texel, s.position);
    textureStore(out_normal, texel, s.normal);
}
