// What both psrao marches share: each pixel's set-up and the march segment clipped
// to the screen. The pass includes a storage file (storage_*.wgsl: ps_load_id).
//! include "lib_math.wgsl"
//! include "lib_frame.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_ao.wgsl"
//! include "lib_sampling.wgsl"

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

// The ray fraction at screen parameter g of a segment whose ends have clip w
// wo and we: 1/w is affine in screen space, so l = g wo / (g wo + (1 - g) we)
// (perspective-correct).
fn ps_ray_fraction(g: f32, wo: f32, we: f32) -> f32 {
    return (g * wo) / (g * wo + (1.0 - g) * we);
}

// One direction's march segment, from o (clip position clip_o, pixel s0) along
// the unit direction w out to the radius r: clipped to the near plane (points
// behind the eye do not project) it ends at ray distance `reach`, clip position
// `clip_e` and pixel `se`; the fraction `g` of the screen segment s0 -> se lies
// inside the viewport (ps_clip_to_rect).
struct PsMarchEnd {
    reach: f32,
    clip_e: vec4f,
    se: vec2f,
    g: f32,
}

fn ps_march_end(o: vec3f, w: vec3f, r: f32, clip_o: vec4f, s0: vec2f, fsize: vec2f) -> PsMarchEnd {
    let near = ps_frame.near;
    var reach = r;
    var clip_e = ps_frame.view_proj * vec4f(o + w * r, 1.0);
    if (clip_e.w < near) {
        let f = (clip_o.w - near) / (clip_o.w - clip_e.w);
        reach = r * clamp(f, 0.0, 1.0);
        clip_e = ps_frame.view_proj * vec4f(o + w * reach, 1.0);
    }
    let se = ps_clip_to_pixel(clip_e, fsize);
    return PsMarchEnd(reach, clip_e, se, ps_clip_to_rect(s0, se, fsize));
}

// The secondary-ray offset of a pixel whose stored triangle is id (+ 1): the frame's
// self_offset, or with a packing box per mesh (pack_count > 0, packed storage only)
// its own box's, kept in the box's pack_min.w; plus float32 rounding at |p|.
fn ps_pixel_offset(id: u32, p: vec3f) -> f32 {
    if (ps_frame_counts.pack_count == 0u || id == 0u) {
        return ps_origin_offset(p);
    }
    return ps_frame_counts.pack_min[ps_pack_box_of(id)].w + ps_rounding_offset(p);
}

// What every direction of one pixel shares, in either march.
struct PsAoRay {
    o: vec3f,  // the origin, offset along the normal
    basis: mat3x3f,
    clip_o: vec4f,
    s0: vec2f,
    shift: vec2u,
    h: u32,  // the pixel's hash: the linear march's step jitter
    own_id: u32,
    steps: u32,  // the linear march's steps, the hierarchical march's iteration cap
    start: u32,  // which point of the direction set comes first (lib_sequence.wgsl)
}

// The pixel's set-up: its origin, frame and noise.
fn ps_ao_ray(gid: vec3u, px: PsAoPixel) -> PsAoRay {
    let p = px.position.xyz;
    let n = px.normal.xyz;
    // Offset along the geometric normal by the error bound (lib_frame.wgsl), with a
    // packing box per mesh the bound of the pixel's own mesh's box (renderer.box_offsets).
    let own_id = ps_load_id(px.texel);
    let o = p + n * ps_pixel_offset(own_id, p);
    let clip_o = ps_frame.view_proj * vec4f(o, 1.0);
    let h = ps_hash3(gid.x, gid.y, ps_frame.seed);
    // --adaptive marches only the first direction where a tile is open: with the
    // lattice its first point must be any of them (uniform over the square), not
    // the one next to the cell every pixel starts in.
//!if ADAPTIVE
    let start = ps_pcg(h ^ 0x2c1b3c6du) % max(ps_frame.samples, 1u);
//!else
    let start = 0u;
//!endif
    return PsAoRay(
        o,
        ps_onb(n),
        clip_o,
        ps_clip_to_pixel(clip_o, vec2f(ps_frame.size)),
        ps_pixel_shift(gid.xy, ps_frame.seed, ps_frame_counts.noise),
        h,
        own_id,
        max(ps_frame_counts.steps, 1u),
        start,
    );
}
