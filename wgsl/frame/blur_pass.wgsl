// Blur pass (compute): separable, depth- and normal-aware (a cross-bilateral
// filter): a neighbour counts by a Gaussian of its pixel distance, times
// exp(-(dz / (sigma * z))^2) for its relative depth difference, times
// max(0, n . n')^power. Run twice, along x then y (AXIS). On the AO's grid: with
// AO_HALF (--ao-resolution half) a tap k texels away is 2k image pixels away, and
// each reads the surface at its block's first pixel.
// FIT = 1 (--blur-fit linear): instead of the taps' weighted mean, the value at
// the pixel of their weighted least-squares line (a first-order local
// regression, as in Moon, Carr and Yoon 2014, "Adaptive Rendering Based on
// Weighted Local Regression"). Where the weights are symmetric the two agree;
// where the taps lie on one side (a crease, a silhouette, the image edge) the
// mean is biased by the AO's slope (thin, 192x144, 16 directions: +0.03 too
// open along the floor-wall crease), the line is not.
// FIT = 2 (--blur-fit quadratic): the value at the pixel of their weighted
// least-squares parabola (second-order local regression, the same paper; a
// bilateral Savitzky-Golay filter). The line takes off the slope's bias, not
// the curvature's: where AO bends down (the knee at the occlusion radius, a
// contact shadow's valley) the mean and the line are darker than the AO by
// about half its curvature x the taps' variance, so a wide line darkens (thin,
// 8 directions, b8: bias -0.0019, most of its MAE). The parabola has no such
// term and can be blurred wider.
//! include "lib_frame.wgsl"
//! include "lib_camera.wgsl"

override AXIS: u32 = 0u;
override FIT: u32 = 0u;

@group(0) @binding(21) var in_normal: texture_2d<f32>;
@group(0) @binding(31) var in_ao: texture_2d<f32>;
@group(0) @binding(32) var out_ao: texture_storage_2d<r32float, write>;

// The weighted least-squares parabola c0 + c1 x + c2 x^2 through the taps, at x = 0:
// c0 of G c = t with G = [[1, m1, m2], [m1, m2, m3], [m2, m3, m4]] (the taps'
// normalised moments m, t = (mean, mxa)), by Cramer's rule. Where the taps' offsets
// do not determine a parabola it falls back to the line, and where they do not
// determine that either, to the mean. The test is on det(G) / var^3, which reads
// the weights' shape, not their width (Gaussian weights: 2, three equal taps 0.5,
// two taps 0): det(G) alone would reject narrow windows that are well shaped.
fn quadratic_at_pixel(mean: f32, m: vec4f, t: vec2f) -> f32 {
    let var_x = m.y - m.x * m.x;
    // no spread (var_x * radius^2 is the line's variance in pixels, as for FIT = 1)
    if (var_x * f32(ps_frame.blur_radius * ps_frame.blur_radius) <= 1e-3) {
        return mean;
    }
    let c22 = m.y * m.w - m.z * m.z;
    let det = c22 - m.x * (m.x * m.w - m.y * m.z) + m.y * (m.x * m.z - m.y * m.y);
    if (det <= 0.1 * var_x * var_x * var_x) {
        let slope = (t.x - m.x * mean) / var_x;
        return clamp(mean - slope * m.x, 0.0, 1.0);
    }
    let num = mean * c22 - m.x * (t.x * m.w - m.z * t.y) + m.y * (t.x * m.z - m.y * t.y);
    return clamp(num / det, 0.0, 1.0);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_ao_size();  // the AO's grid; the normals are the render grid's
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    let centre = textureLoad(in_ao, texel, 0).x;
    let nz = textureLoad(in_normal, ps_ao_gbuffer_texel(texel), 0);
    if (nz.w <= 0.0) {
        textureStore(out_ao, texel, vec4f(centre));
        return;
    }
    let radius = i32(ps_frame.blur_radius);
    let sigma_px = max(f32(radius) * 0.5, 0.5);
    let step = select(vec2i(0, 1), vec2i(1, 0), AXIS == 0u);
    var sum = 0.0;
    var weight = 0.0;
    var sum_k = 0.0;  // FIT: the weighted moments of the tap offset k
    var sum_kk = 0.0;
    var sum_ka = 0.0;
    // FIT = 2: the moments of x = k / radius (O(1) at every radius, so that the
    // 3x3 system below keeps f32's precision): powers 1..4, and x a, x^2 a
    let inv_r = 1.0 / f32(max(radius, 1));
    var mx = vec4f(0.0);
    var mxa = vec2f(0.0);
    for (var k = -radius; k <= radius; k++) {
        let at = texel + step * k;
        if (!ps_in_bounds(at, size)) {
            continue;
        }
        let tap = textureLoad(in_normal, ps_ao_gbuffer_texel(at), 0);
        if (tap.w <= 0.0) {
            continue;
        }
        let fk = f32(k) / sigma_px;
        let terms = ps_surface_terms(nz, tap);
        let wgt = exp(-0.5 * fk * fk - terms.x) * terms.y;
        let a = textureLoad(in_ao, at, 0).x;
        sum += wgt * a;
        weight += wgt;
        if (FIT == 1u) {
            let x = f32(k);
            sum_k += wgt * x;
            sum_kk += wgt * x * x;
            sum_ka += wgt * x * a;
        }
        if (FIT == 2u) {
            let x = f32(k) * inv_r;
            let x2 = x * x;
            mx += wgt * vec4f(x, x2, x2 * x, x2 * x2);
            mxa += wgt * a * vec2f(x, x2);
        }
    }
    // The centre tap always has weight 1 (dz = 0, n . n = 1), so weight > 0.
    var out = select(centre, sum / weight, weight > 0.0);
    if (FIT == 2u && weight > 0.0) {
        out = quadratic_at_pixel(out, mx / weight, mxa / weight);
    }
    if (FIT == 1u && weight > 0.0) {
        // the line a = mean + slope (k - mean_k) at k = 0; no slope where the taps
        // barely spread (a lone centre: variance 0)
        let mean_k = sum_k / weight;
        let var_k = sum_kk / weight - mean_k * mean_k;
        if (var_k > 1e-3) {
            let slope = (sum_ka / weight - mean_k * out) / var_k;
            out = clamp(out - slope * mean_k, 0.0, 1.0);
        }
    }
    textureStore(out_ao, texel, vec4f(out));
}
