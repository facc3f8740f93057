// A triangle as read back from the per-pixel storage. id = triangle index + 1,
// 0 = empty texel (background).
struct PsTri {
    v0: vec3f,
    v1: vec3f,
    v2: vec3f,
    id: u32,
}

fn ps_empty_tri() -> PsTri {
    return PsTri(vec3f(0.0), vec3f(0.0), vec3f(0.0), 0u);
}
