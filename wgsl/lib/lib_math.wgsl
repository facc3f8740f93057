// Shared math: finiteness tests by bits and the orthonormal frame.
// Prefix ps_ on every shared symbol so includes never clash.

const PS_PI: f32 = 3.14159265358979;

// Largest finite float32 (WGSL has no infinity literal): e.g. the depth bound of
// an empty pyramid cell, which never blocks a skip.
const PS_BIG: f32 = 3.40282347e38;

// WGSL lets an implementation assume no Inf/NaN exists, so `x == x` tests may be
// folded away. Test the exponent bits instead (robustness.md, "WGSL behaviour").
fn ps_is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn ps_is_finite3(v: vec3f) -> bool {
    return ps_is_finite(v.x) && ps_is_finite(v.y) && ps_is_finite(v.z);
}

// Orthonormal basis around a unit normal n: the revised branchless frame of
// Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin 2017, "Building an
// Orthonormal Basis, Revisited" (JCGT 6(1)). Frisvad's 2012 frame loses
// orthonormality near n = -z. WGSL's sign(0) is 0, which would make a = -inf at
// n.z = 0, hence the select.
fn ps_onb(n: vec3f) -> mat3x3f {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3f(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3f(b, s + n.y * n.y * a, -n.y);
    return mat3x3f(t, bt, n);
}
