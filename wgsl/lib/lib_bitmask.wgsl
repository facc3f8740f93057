// A slice's hemisphere as a bitmask of 32 sectors (Therrien, Levesque, Gilet
// 2023, "Screen Space Indirect Lighting with Visibility Bitmask"), shared by
// vbao (vbao_pass.wgsl) and psrao's slice estimator (ao_slice_pass.wgsl).
// The hemisphere around the normal projected into the slice plane, angles
// gamma - pi/2 .. gamma + pi/2 from the view vector v, in units where 0 is
// gamma - pi/2 and 1 is gamma + pi/2; sector k covers [k, k + 1) / 32.
//! include "lib_math.wgsl"
//! include "lib_sampling.wgsl"

const VB_SECTORS: u32 = 32u;

// Slice sl's offset u of its sectors' test points ((k + u) / 32, vb_sector_bits)
// from the pixel's hash h: uniform per pixel and slice, so each sector's test is
// unbiased over the noise.
fn vb_sector_offset(h: u32, sl: u32) -> f32 {
    return ps_unit(ps_pcg(h ^ (sl * 0x2c1b3c6du + 0x297a2d39u)));
}

// int_0^theta cos(x - gamma) |sin x| dx for theta = gamma + delta, |gamma|,
// |delta| <= pi/2: XeGTAO's iarc times sign(theta) (the integrand's |sin x|),
// from cg, sg = cos, sin gamma and c2d, s2d = cos, sin 2 delta:
// cos(2 theta - gamma) = cos(gamma + 2 delta).
fn vb_cdf(cg: f32, sg: f32, theta: f32, c2d: f32, s2d: f32) -> f32 {
    return sign(theta) * (cg + 2.0 * theta * sg - (cg * c2d - sg * s2d)) * 0.25;
}

// The sectors (bits k) whose test point (k + u) / 32 lies in [lo, hi], both in
// units of the hemisphere (0: gamma - pi/2, 1: gamma + pi/2).
fn vb_sector_bits(lo: f32, hi: f32, u: f32) -> u32 {
    let n = f32(VB_SECTORS);
    let first = max(ceil(lo * n - u), 0.0);
    let last = min(floor(hi * n - u), n - 1.0);
    if (!(first <= last)) {
        return 0u;
    }
    let a = u32(first);
    let b = u32(last);
    return (0xffffffffu >> (31u - b)) & (0xffffffffu << a);
}

// The cosine-weighted visibility of a slice whose sectors `occluded` are shut,
// GTAO's slice integrand integrated over each open sector (without the slice's
// weight |n_p|): x the open sectors' share, y the whole hemisphere's. The
// sector boundaries delta_b = -pi/2 + b pi/32 step 2 delta by a fixed rotation
// (32 steps: a few ulp of drift, no sin/cos per sector).
fn vb_slice_visibility(occluded: u32, gamma: f32) -> vec2f {
    let lo_angle = gamma - 0.5 * PS_PI;  // sector 0 starts here
    let cg = cos(gamma);
    let sg = sin(gamma);
    let width = PS_PI / f32(VB_SECTORS);
    let rc = cos(2.0 * width);
    let rs = sin(2.0 * width);
    var c2d = -1.0;  // 2 delta_0 = -pi
    var s2d = 0.0;
    var g0 = vb_cdf(cg, sg, lo_angle, c2d, s2d);
    let g_lo = g0;
    var slice = 0.0;
    for (var b = 0u; b < VB_SECTORS; b++) {
        let c_next = c2d * rc - s2d * rs;
        s2d = s2d * rc + c2d * rs;
        c2d = c_next;
        let g1 = vb_cdf(cg, sg, lo_angle + f32(b + 1u) * width, c2d, s2d);
        if ((occluded & (1u << b)) == 0u) {
            slice += g1 - g0;
        }
        g0 = g1;
    }
    return vec2f(slice, g0 - g_lo);
}
