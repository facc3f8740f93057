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

fn ps_sequence(j: u32, shift: vec2u, start: u32) -> vec2f {
//!if LATTICE
    let n = max(ps_frame.samples, 1u);
    let k = j / n;
    let i = (j - k * n + start) % n;
    let ab = vec2f(ps_unit(shift.x + k * PS_R2_A1), ps_unit(shift.y + k * PS_R2_A2));
    let b = ps_frame.lattice_basis;
    let cell = ab.x * vec2f(b.xy) + ab.y * vec2f(b.zw);
    let p = (vec2f(f32(i), f32((i * ps_frame.lattice_g) % n)) + cell) / f32(n);
    // fract rounds to 1.0 just below an integer: keep u < 1 (robustness.md, "Sampling")
    return min(p - floor(p), vec2f(1.0 - 1.0 / 16777216.0));
//!else
    return ps_r2(j, shift);
//!endif
}
