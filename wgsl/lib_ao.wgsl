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
