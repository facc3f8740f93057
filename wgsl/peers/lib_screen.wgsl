// Screen-space helpers shared by the peer AO passes (ssao, hbao, gtao, alchemy,
// rtao): projection of camera-relative points to pixels, the view basis, the
// G-buffer reads and the falloff weight. Prefix ps_ss_ (lib_screen).
//! include "lib_ao.wgsl"
//! include "lib_camera.wgsl"
//! include "lib_math.wgsl"
//! include "lib_sampling.wgsl"

// Unit camera basis in the camera-relative space: right, up, forward.
fn ps_ss_right() -> vec3f { return normalize(ps_frame.ray_x.xyz); }
fn ps_ss_up() -> vec3f { return normalize(ps_frame.ray_y.xyz); }
fn ps_ss_forward() -> vec3f { return ps_frame.ray_z.xyz; }

// Continuous pixel coordinates (y down, pixel centres at +0.5) of a
// camera-relative point; w of the result is the clip w (> near in front).
fn ps_ss_project(q: vec3f) -> vec3f {
    let clip = ps_frame.view_proj * vec4f(q, 1.0);
    return vec3f(ps_clip_to_pixel(clip, vec2f(ps_frame.size)), clip.w);
}

// Pixels per world unit, at linear view depth `depth`, in the image plane.
fn ps_ss_pixels_per_unit(depth: f32) -> f32 {
    return 0.5 * f32(ps_frame.size.y) / (max(depth, ps_frame.near) * length(ps_frame.ray_y.xyz));
}

// The G-buffer at a texel: camera-relative point (w = 1 where covered) and
// geometric normal (w = linear view depth).
fn ps_ss_position(texel: vec2i) -> vec4f { return textureLoad(in_position, texel, 0); }
fn ps_ss_normal(texel: vec2i) -> vec4f { return textureLoad(in_normal, texel, 0); }

// Linear view depth of the stored surface along the eye ray through q: the ray
// is cut with the plane of the texel's stored triangle (point + normal), which is
// exact for flat triangles and removes the half-pixel error of comparing with the
// texel centre's depth. Falls back to the texel centre's depth at grazing planes.
fn ps_ss_surface_depth_along(q: vec3f, texel: vec2i) -> f32 {
    let sp = ps_ss_position(texel);
    let sn = ps_ss_normal(texel);
    let dir = normalize(q);
    let denom = dot(sn.xyz, dir);
    let num = dot(sn.xyz, sp.xyz);
    if (abs(denom) > 1e-3) {
        let t = num / denom;
        if (t > 0.0 && ps_is_finite(t)) {
            return t * dot(dir, ps_ss_forward());
        }
    }
    return sn.w;
}

// Per-pixel noise shared by the peers: a hash of the pixel and the seed. Frame k
// > 0 of an accumulation hashes the seed with k, so frames are decorrelated (a
// single frame, k = 0, is unchanged).
fn ps_ss_seed() -> u32 {
    let k = ps_frame.frame_index;
    return select(ps_frame.seed, ps_pcg(ps_frame.seed ^ ps_pcg(k)), k > 0u);
}

fn ps_ss_noise(gid: vec2u) -> u32 {
    return ps_hash3(gid.x, gid.y, ps_ss_seed());
}

// The pixel's rotation of its directions or slices (lib_sampling.wgsl
// ps_pixel_shift: white or interleaved by the noise setting), with the frame's
// seed. With white noise its x is ps_pcg(ps_ss_noise(gid)).
fn ps_ss_shift(gid: vec2u) -> vec2u {
    return ps_pixel_shift(gid, ps_ss_seed(), ps_frame_counts.noise);
}

// The surface point seen through the continuous pixel position `px`, taken on
// the plane of the triangle stored at `texel` (the texel containing px). A
// march along an exact screen line then samples exactly the slice plane; the
// texel centre alone is up to half a pixel off it, which on a grazing plane
// tilts the horizon by many degrees at the first steps. Falls back to the
// texel's own point at grazing planes (|n . d| <= 1e-3).
fn ps_ss_surface_point(px: vec2f, texel: vec2i) -> vec3f {
    let sp = ps_ss_position(texel);
    let sn = ps_ss_normal(texel);
    let size = vec2f(ps_frame.size);
    let dir = ps_camera_dir(px, size, ps_frame.ray_x.xyz, ps_frame.ray_y.xyz, ps_frame.ray_z.xyz);
    let denom = dot(sn.xyz, dir);
    if (abs(denom) > 1e-3) {
        let t = dot(sn.xyz, sp.xyz) / denom;
        if (t > 0.0 && ps_is_finite(t)) {
            return dir * t;
        }
    }
    return sp.xyz;
}

// One slice of a horizon-based peer (GTAO, vbao: Jimenez, Wu, Pesce, Jarabo 2016,
// "Practical Real-Time Strategies for Accurate Indirect Occlusion"): slice sl of
// `slices`, rotated by `rot` in [0, 1); its screen direction omega (pixels, y
// down, phi in [-pi/2, pi/2): half a turn covers every slice plane), the unit
// direction e1 in the slice perpendicular to the view vector v (towards +omega),
// and the normal n projected into the slice plane with its length.
struct PsSlice {
    omega: vec2f,
    e1: vec3f,
    np: vec3f,
    np_len: f32,
}

fn ps_ss_slice(sl: u32, slices: u32, rot: f32, v: vec3f, n: vec3f) -> PsSlice {
    let phi = (fract((f32(sl) + rot) / f32(slices)) - 0.5) * PS_PI;
    let omega = vec2f(cos(phi), sin(phi));
    let dir_w = omega.x * ps_ss_right() - omega.y * ps_ss_up();
    let e1 = normalize(dir_w - dot(dir_w, v) * v);
    let axis = cross(e1, v);
    let np = n - axis * dot(n, axis);
    return PsSlice(omega, e1, np, length(np));
}

// The angle gamma of the projected normal from the view vector in the slice plane
// (signed towards e1), for a slice whose projected normal is not zero.
fn ps_ss_slice_gamma(sl: PsSlice, v: vec3f) -> f32 {
    let cos_n = clamp(dot(sl.np, v) / sl.np_len, 0.0, 1.0);
    return select(-1.0, 1.0, dot(sl.np, sl.e1) >= 0.0) * acos(cos_n);
}

// Distance in pixels of a slice's tap k of `steps` (jittered, squared spacing: dense
// near the pixel, Jimenez et al.), at least min_px.
fn ps_ss_tap_offset(k: u32, steps: u32, jitter: f32, radius_px: f32, min_px: f32) -> f32 {
    var s = (f32(k) + jitter) / f32(steps);
    s = s * s;
    return max(s * radius_px, min_px);
}

// The slice's tap `off` pixels from the pixel centre along sgn * omega: the vector
// from p to the surface there (on the plane of the texel's stored triangle), w = 1;
// w = 0 where the tap leaves the screen or sees the background.
fn ps_ss_slice_tap(centre: vec2f, omega: vec2f, sgn: f32, off: f32, p: vec3f) -> vec4f {
    let spx = centre + sgn * off * omega;
    let at = vec2i(floor(spx));
    if (!ps_in_bounds(at, ps_frame.size)) {
        return vec4f(0.0);
    }
    if (ps_ss_position(at).w == 0.0) {
        return vec4f(0.0);
    }
    return vec4f(ps_ss_surface_point(spx, at) - p, 1.0);
}
