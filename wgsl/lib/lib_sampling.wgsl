// Deterministic per-pixel noise and cosine-weighted hemisphere directions.
//! include "lib_math.wgsl"

// PCG hash (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering", JCGT 9(3)).
fn ps_pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn ps_hash3(a: u32, b: u32, c: u32) -> u32 {
    return ps_pcg(a ^ ps_pcg(b ^ ps_pcg(c)));
}

// u32 -> [0, 1): keep the top 24 bits so 0xFFFFFFFF maps to 1 - 2^-24, never 1.0
// (x * 2^-32 rounds to exactly 1.0 in f32; robustness.md, "Sampling").
fn ps_unit(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

// R2 low-discrepancy sequence (Roberts 2018, "The Unreasonable Effectiveness of
// Quasirandom Sequences") in integer form: alpha = (1/g, 1/g^2) as 0.32 fixed
// point, g the plastic number. Adding a per-pixel shift modulo 2^32 is an exact
// Cranley-Patterson rotation; the float form fract(n * alpha) loses resolution.
const PS_R2_A1: u32 = 3242174889u;  // round(2^32 / 1.32471795724474602596)
const PS_R2_A2: u32 = 2447445413u;  // round(2^32 / 1.32471795724474602596^2)

fn ps_r2(i: u32, shift: vec2u) -> vec2f {
    return vec2f(ps_unit(i * PS_R2_A1 + shift.x), ps_unit(i * PS_R2_A2 + shift.y));
}

// The order in which a 4x4 tile's pixels take the 16 lattice points below (a
// Bayer matrix): any 2x2 block of pixels holds points 0, 4, 8, 12 plus a
// constant, one in each quarter of the square along both axes.
const PS_BAYER4 = array<u32, 16>(0u, 8u, 2u, 10u, 12u, 4u, 14u, 6u, 3u, 11u, 1u, 9u, 15u, 7u, 13u, 5u);

// Per-pixel noise modes (the noise setting): a hash per pixel, or per 4x4 tile.
const PS_NOISE_WHITE: u32 = 0u;
const PS_NOISE_INTERLEAVED: u32 = 1u;

// The Cranley-Patterson shift of pixel `gid`'s direction sequence (0.32 fixed
// point, for ps_r2). White noise: from the pixel's hash. Interleaved: from its
// 4x4 tile's hash, plus the pixel's point k of the rank-1 lattice
// (k, 7k mod 16) / 16. Each pixel's shift is still uniform on the square, but a
// tile's 16 shifts are stratified, so the blur's average over a tile sees the
// sequence at 16 offsets that fill the gaps between its points (Keller and
// Heidrich 2001, "Interleaved Sampling"; XeGTAO's spatial noise does this for
// one sample per pixel).
fn ps_pixel_shift(gid: vec2u, seed: u32, mode: u32) -> vec2u {
    if (mode == PS_NOISE_WHITE) {
        let h = ps_hash3(gid.x, gid.y, seed);
        return vec2u(ps_pcg(h), ps_pcg(h ^ 0x9e3779b9u));
    }
    let h = ps_hash3(gid.x >> 2u, gid.y >> 2u, seed);
    let k = PS_BAYER4[(gid.x & 3u) + 4u * (gid.y & 3u)];
    let offset = vec2u(k, (7u * k) & 15u) << vec2u(28u);
    return vec2u(ps_pcg(h), ps_pcg(h ^ 0x9e3779b9u)) + offset;
}

// Concentric square-to-disk map (Shirley & Chiu 1997, "A Low Distortion Map
// Between Disk and Square"); its angles stay in [-pi/4, 3pi/4], inside the range
// where WGSL's sin/cos are accurate.
fn ps_concentric_disk(u: vec2f) -> vec2f {
    let a = 2.0 * u - vec2f(1.0);
    if (a.x == 0.0 && a.y == 0.0) {
        return vec2f(0.0);
    }
    var r: f32;
    var phi: f32;
    if (abs(a.x) > abs(a.y)) {
        r = a.x;
        phi = (PS_PI / 4.0) * (a.y / a.x);
    } else {
        r = a.y;
        phi = PS_PI / 2.0 - (PS_PI / 4.0) * (a.x / a.y);
    }
    return r * vec2f(cos(phi), sin(phi));
}

// Cosine-weighted direction around +z (Malley's method): with these directions
// the accessibility A(x) is the plain fraction of unoccluded directions.
fn ps_cosine_hemisphere(u: vec2f) -> vec3f {
    let d = ps_concentric_disk(u);
    return vec3f(d, sqrt(max(0.0, 1.0 - dot(d, d))));
}
