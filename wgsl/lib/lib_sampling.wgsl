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
