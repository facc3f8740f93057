// What both psrao marches share: the march segment clipped to the screen.
//! include "lib_math.wgsl"

// Largest f in [0, 1] with a + f (b - a) inside [0, size] (Liang-Barsky, with
// a inside). Positive-form tests, so a NaN end point gives 0 (no march).
fn ps_clip_to_rect(a: vec2f, b: vec2f, size: vec2f) -> f32 {
    let d = b - a;
    if (!(ps_is_finite(d.x) && ps_is_finite(d.y))) {
        // One NaN component skipped both of its tests below and left f = 1: the
        // march then stepped to NaN texels (docs/robustness.md, fix 3).
        return 0.0;
    }
    var f = 1.0;
    if (d.x > 0.0) { f = min(f, (size.x - a.x) / d.x); }
    if (d.x < 0.0) { f = min(f, -a.x / d.x); }
    if (d.y > 0.0) { f = min(f, (size.y - a.y) / d.y); }
    if (d.y < 0.0) { f = min(f, -a.y / d.y); }
    if (f >= 0.0 && f <= 1.0) {
        return f;
    }
    return 0.0;
}
