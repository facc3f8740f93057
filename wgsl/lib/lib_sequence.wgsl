// A pixel's direction sequence on the unit square (the --directions setting):
// point j of the pixel whose Cranley-Patterson shift is `shift` (0.32 fixed
// point, lib_sampling.wgsl ps_pixel_shift). LATTICE = 0: the R2 sequence
// (ps_r2), the thesis' frame. LATTICE = 1: a rank-1 lattice of N = samples points
// per frame (wgpu_psrao/lattice.py: the generator g with the largest minimum
// distance, Dammertz and Keller 2008), the shift taken as a point a b1 + b b2 of
// one fundamental cell of it: the same distribution of point sets as a shift
// over the whole square (the lattice is invariant under its own translations:
// unbiased), but point i of every pixel lies in the cell next to lattice point i,
// so neighbouring pixels march similar directions in the same iteration (a CPU
// adapter's SIMD lanes then wait less on one another), and a 4x4 tile's
// stratified shifts (interleaved noise) make its 16 sets one lattice 16 times
// denser for the blur. Frame k of an accumulation (j = k N + i) moves the shift
// by R2 point k in cell coordinates: a new cell point, low-discrepancy over
// frames. `start` rotates which point comes first (--adaptive marches only the
// first where a tile is open: it must be uniform over the square on its own).
//! include "lib_frame.wgsl"
//! include "lib_sampling.wgsl"

// Point j of the n-point lattice with generator g and reduced basis b1 = basis.xy,
// b2 = basis.zw (units of 1/n), in the order rotated by `start`, shifted by
// a b1 + b b2 with (a, b) = the shift (0.32 fixed point) plus R2 point k = j / n.
fn ps_lattice(j: u32, shift: vec2u, start: u32, n: u32, g: u32, basis: vec4i) -> vec2f {
    let k = j / n;
    let i = (j - k * n + start) % n;
    let ab = vec2f(ps_unit(shift.x + k * PS_R2_A1), ps_unit(shift.y + k * PS_R2_A2));
    let cell = ab.x * vec2f(basis.xy) + ab.y * vec2f(basis.zw);
    let p = (vec2f(f32(i), f32((i * g) % n)) + cell) / f32(n);
    // fract rounds to 1.0 just below an integer: keep u < 1 (robustness.md, "Sampling")
    return min(p - floor(p), vec2f(1.0 - 1.0 / 16777216.0));
}

fn ps_sequence(j: u32, shift: vec2u, start: u32) -> vec2f {
//!if LATTICE
    let n = max(ps_frame.samples, 1u);
    return ps_lattice(j, shift, start, n, ps_frame.lattice_g, ps_frame.lattice_basis);
//!else
    return ps_r2(j, shift);
//!endif
}
