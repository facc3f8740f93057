// Upsample pass (compute, --ao-resolution half): the AO from its half grid, where
// texel q was marched from render texel 2q + guard (ps_ao_gbuffer_texel), to every
// image pixel p. The four half-grid texels around p (p's own block's and the next
// ones towards p: bilinear weights 1 or 1/2 per axis, so an even pixel takes its
// texel alone) each count by the bilinear weight times the blur's depth and normal
// weights against p's surface (blur_pass.wgsl: exp(-(dz / (sigma z))^2) and
// max(0, n . n')^power): a joint-bilateral upsample (Kopf, Cohen, Lischinski and
// Uyttendaele 2007), so a silhouette does not bleed a far surface's AO onto a near
// one. Where no neighbour shares p's surface (every weight below 1e-6) p takes the
// one whose surface is closest to its own, and where no neighbour is covered, 1
// (open). The numpy mirror is wgpu_psrao/upsample.py.
//! include "lib_frame.wgsl"

@group(0) @binding(20) var in_position: texture_2d<f32>;
@group(0) @binding(21) var in_normal: texture_2d<f32>;
@group(0) @binding(31) var in_ao: texture_2d<f32>;
@group(0) @binding(32) var out_ao: texture_storage_2d<r32float, write>;

// The blur's weight of a neighbour with normal and view depth `q` for a pixel `p`.
fn surface_weight(p: vec4f, q: vec4f) -> f32 {
    let terms = ps_surface_terms(p, q);
    return exp(-terms.x) * terms.y;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_image_size();
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    let g = texel + ps_guard();
    if (textureLoad(in_position, g, 0).w == 0.0) {
        textureStore(out_ao, texel, vec4f(1.0));
        return;
    }
    let own = textureLoad(in_normal, g, 0);
    let last = vec2i(ps_ao_size()) - 1;
    let base = texel / 2;
    let odd = vec2f(texel & vec2i(1));  // 0 on the block's first pixel, 1 on its second
    var sum = 0.0;
    var weight = 0.0;
    var best = -1.0;
    var best_ao = 1.0;
    for (var k = 0; k < 4; k++) {
        let d = vec2i(k & 1, k >> 1);
        // bilinear: 1 - 0.5 odd at offset 0, 0.5 odd at offset 1
        let b = mix(1.0 - 0.5 * odd, 0.5 * odd, vec2f(d));
        let q = min(base + d, last);
        let bw = b.x * b.y;
        let at = ps_ao_gbuffer_texel(q);
        if (bw == 0.0 || textureLoad(in_position, at, 0).w == 0.0) {
            continue;
        }
        let sw = surface_weight(own, textureLoad(in_normal, at, 0));
        let a = textureLoad(in_ao, q, 0).x;
        sum += bw * sw * a;
        weight += bw * sw;
        if (sw > best) {
            best = sw;
            best_ao = a;
        }
    }
    textureStore(out_ao, texel, vec4f(select(best_ao, sum / weight, weight > 1e-6)));
}
