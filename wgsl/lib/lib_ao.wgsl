// What every AO pass shares, psrao's and the peers': the surface inputs, the AO
// output and the falloff weight of a hit at distance t.
//! include "lib_frame.wgsl"

@group(0) @binding(20) var in_position: texture_2d<f32>;
@group(0) @binding(21) var in_normal: texture_2d<f32>;
@group(0) @binding(30) var out_ao: texture_storage_2d<r32float, write>;

// 0: none (hard cut-off at R: the exact A(x)), 1: linear 1 - t/R,
// 2: quadratic 1 - (t/R)^2. Compiled in, so the unused weights are not in the
// pipeline.
override FALLOFF: u32 = 0u;

fn ps_hit_weight(t: f32, r: f32) -> f32 {
    if (!(t <= r)) {
        return 0.0;
    }
    if (FALLOFF == 1u) {
        return clamp(1.0 - t / r, 0.0, 1.0);
    }
    if (FALLOFF == 2u) {
        let x = t / r;
        return clamp(1.0 - x * x, 0.0, 1.0);
    }
    return 1.0;
}

// An AO pass's pixel: its texel in the render grid (guard band included: where
// every G-buffer read and every projection is), the texel of the AO it writes
// (the image's grid), its camera-relative point (w = 1 where covered) and
// geometric normal (w = view depth).
struct PsAoPixel {
    texel: vec2i,
    out: vec2i,
    position: vec4f,
    normal: vec4f,
}

// Reads the pixel's surface. False, with nothing more to do, outside the image
// (the guard band has no AO of its own) and on the background, whose AO (1:
// open) is then written: background pixels cost nothing. The dispatch covers the
// render grid, so `gid` is a render texel; with AO_HALF (--ao-resolution half) it
// covers the AO's half grid, `gid` is the AO texel, marched from its 2 x 2 block's
// first pixel (ps_ao_gbuffer_texel).
fn ps_ao_pixel(gid: vec3u, px: ptr<function, PsAoPixel>) -> bool {
//!if AO_HALF
    let out = vec2i(gid.xy);
    let texel = ps_ao_gbuffer_texel(out);
//!else
    let texel = vec2i(gid.xy);
    let out = texel - ps_guard();
//!endif
    let image = vec2i(ps_ao_size());
    if (out.x < 0 || out.y < 0 || out.x >= image.x || out.y >= image.y) {
        return false;
    }
    let position = textureLoad(in_position, texel, 0);
    if (position.w == 0.0) {
        textureStore(out_ao, out, vec4f(1.0));
        return false;
    }
    *px = PsAoPixel(texel, out, position, textureLoad(in_normal, texel, 0));
    return true;
}
