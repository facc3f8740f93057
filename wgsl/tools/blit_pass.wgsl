// Blit pass (GUI only): shows a display-referred rgba8unorm image (the
// renderer's colour output or the error heatmap) in the window's view area.
// One full-screen triangle drawn into a viewport; each fragment loads the
// nearest source texel (no filtering, so a scaled-down render shows its real
// pixels). When the canvas texture is *-srgb the hardware encodes on write, so
// the value is decoded first and the window shows the same bytes a PNG of the
// render holds.

override srgb_target: bool = false;

struct BlitRect {
    // view-area origin and size in framebuffer pixels
    origin: vec2f,
    size: vec2f,
};

@group(0) @binding(0) var blit_src: texture_2d<f32>;
@group(0) @binding(1) var<uniform> blit_rect: BlitRect;

struct VsOut {
    @builtin(position) pos: vec4f,
};

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VsOut {
    // (-1,-1), (3,-1), (-1,3): covers the viewport
    let xy = vec2f(f32((vi << 1u) & 2u), f32(vi & 2u)) * 2.0 - 1.0;
    var out: VsOut;
    out.pos = vec4f(xy, 0.0, 1.0);
    return out;
}

fn blit_srgb_to_linear(c: vec3f) -> vec3f {
    // IEC 61966-2-1 sRGB decoding
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3f(2.4));
    return select(hi, lo, c <= vec3f(0.04045));
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4f {
    let dims = vec2f(textureDimensions(blit_src));
    let uv = (in.pos.xy - blit_rect.origin) / blit_rect.size;
    let texel = vec2i(clamp(floor(uv * dims), vec2f(0.0), dims - 1.0));
    var c = textureLoad(blit_src, texel, 0).rgb;
    if (srgb_target) {
        c = blit_srgb_to_linear(c);
    }
    return vec4f(c, 1.0);
}
