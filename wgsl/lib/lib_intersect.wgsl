// Ray-triangle and ray-plane intersection.
//! include "lib_math.wgsl"

fn ps_max_dim(v: vec3f) -> u32 {
    if (v.x > v.y) {
        return select(2u, 0u, v.x > v.z);
    }
    return select(2u, 1u, v.y > v.z);
}

// Component k of v by selects, not v[k]: a dynamically indexed vector is spilled
// to function memory, and on lavapipe (Mesa 22.3) every dispatch of a shader with
// such a spill leaked ~380 KiB of host memory (measured; see docs/reliability.md).
fn ps_component(v: vec3f, k: u32) -> f32 {
    return select(select(v.z, v.y, k == 1u), v.x, k == 0u);
}

fn ps_permute(v: vec3f, kx: u32, ky: u32, kz: u32) -> vec3f {
    return vec3f(ps_component(v, kx), ps_component(v, ky), ps_component(v, kz));
}

// Cross product of a triangle's edges, each scaled by its largest component first
// so that neither tiny (1e-20) nor huge (1e20) triangles underflow or overflow and
// the test below is the same at every scale (no absolute epsilon); 0 when the
// triangle is degenerate: edges parallel to within float32 rounding (sin of the
// angle between them below 2^-20, about 1e-6) or not finite. Without it, a ray
// through an exactly collinear triangle such as (0,0,0), (1,1,1), (0.5,0.5,0.5)
// hit it: after the shear the three edge functions are rounding noise of one
// sign and det != 0 (docs/robustness.md, fix 1).
fn ps_scaled_cross(p0: vec3f, p1: vec3f, p2: vec3f) -> vec3f {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let m1 = max(abs(e1.x), max(abs(e1.y), abs(e1.z)));
    let m2 = max(abs(e2.x), max(abs(e2.y), abs(e2.z)));
    if (!(m1 > 0.0 && m2 > 0.0 && ps_is_finite(m1) && ps_is_finite(m2))) {
        return vec3f(0.0);
    }
    let a = e1 / m1;
    let b = e2 / m2;
    let c = cross(a, b);
    let ok = dot(c, c) > 9.094947e-13 * dot(a, a) * dot(b, b);  // 2^-40 = (2^-20)^2
    return select(vec3f(0.0), c, ok);
}

fn ps_is_degenerate(p0: vec3f, p1: vec3f, p2: vec3f) -> bool {
    return all(ps_scaled_cross(p0, p1, p2) == vec3f(0.0));
}

// Watertight ray-triangle test: Woop, Benthin, Wald 2013, "Watertight
// Ray/Triangle Intersection" (JCGT 2(1)), as in pbrt-v4's IntersectTriangle:
// translate to the ray origin, permute so the largest direction axis is z,
// shear, evaluate the edge functions, inclusive zero test. No absolute epsilon
// on the determinant (it scales with the edge length squared), and every accept
// test is written in positive form so NaN and Inf reject (robustness.md).
// Returns t in (0, t_max] on a hit, -1 otherwise. Two-sided.
fn ps_intersect_triangle(o: vec3f, d: vec3f, p0: vec3f, p1: vec3f, p2: vec3f, t_max: f32) -> f32 {
    if (ps_is_degenerate(p0, p1, p2)) {
        return -1.0;  // as pbrt-v4: degenerate triangles never hit (docs/robustness.md, fix 1)
    }
    let kz = ps_max_dim(abs(d));
    let kx = select(kz + 1u, 0u, kz == 2u);
    let ky = select(kx + 1u, 0u, kx == 2u);
    let dp = ps_permute(d, kx, ky, kz);
    if (!(dp.z != 0.0)) {
        return -1.0;
    }
    var a = ps_permute(p0 - o, kx, ky, kz);
    var b = ps_permute(p1 - o, kx, ky, kz);
    var c = ps_permute(p2 - o, kx, ky, kz);
    let sz = 1.0 / dp.z;
    let sx = -dp.x * sz;
    let sy = -dp.y * sz;
    a = vec3f(a.x + sx * a.z, a.y + sy * a.z, a.z);
    b = vec3f(b.x + sx * b.z, b.y + sy * b.z, b.z);
    c = vec3f(c.x + sx * c.z, c.y + sy * c.z, c.z);
    let e0 = b.x * c.y - b.y * c.x;
    let e1 = c.x * a.y - c.y * a.x;
    let e2 = a.x * b.y - a.y * b.x;
    let inside = (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0);
    let det = e0 + e1 + e2;
    if (inside && det != 0.0) {
        let t_scaled = e0 * (a.z * sz) + e1 * (b.z * sz) + e2 * (c.z * sz);
        let limit = t_max * det;
        let in_range = select(t_scaled < 0.0 && t_scaled >= limit, t_scaled > 0.0 && t_scaled <= limit, det > 0.0);
        if (in_range) {
            let t = t_scaled / det;
            if (t > 0.0 && t <= t_max) {
                return t;
            }
        }
    }
    return -1.0;
}

// Unit geometric normal of a triangle, or 0 for a degenerate one.
fn ps_triangle_normal(p0: vec3f, p1: vec3f, p2: vec3f) -> vec3f {
    let c = ps_scaled_cross(p0, p1, p2);
    if (all(c == vec3f(0.0))) {
        return vec3f(0.0);
    }
    return c * inverseSqrt(dot(c, c));
}

// Ray against the plane of a triangle (no edge tests): the pixel's own
// triangle is known to cover the pixel, so only its plane matters. Returns the
// distance, or -1 when the plane is degenerate, parallel or behind.
fn ps_intersect_plane(o: vec3f, d: vec3f, p0: vec3f, p1: vec3f, p2: vec3f) -> f32 {
    let n = ps_triangle_normal(p0, p1, p2);
    let denom = dot(n, d);
    if (denom != 0.0) {
        let t = dot(n, p0 - o) / denom;
        if (ps_is_finite(t) && t > 0.0) {
            return t;
        }
    }
    return -1.0;
}
