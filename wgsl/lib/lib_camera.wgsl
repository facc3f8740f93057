// Camera rays in the camera-relative space (the eye is the origin).

// Unit direction through pixel coordinate `px` (pixel centres at +0.5) of an
// image of `size`; mirrors Camera.pixel_rays in camera.py.
fn ps_camera_dir(px: vec2f, size: vec2f, ray_x: vec3f, ray_y: vec3f, ray_z: vec3f) -> vec3f {
    let ndc = vec2f(px.x / size.x * 2.0 - 1.0, 1.0 - px.y / size.y * 2.0);
    return normalize(ndc.x * ray_x + ndc.y * ray_y + ray_z);
}

// Continuous pixel coordinates (y down, pixel centres at +0.5) of a clip-space
// point in front of the camera (clip.w > 0).
fn ps_clip_to_pixel(clip: vec4f, size: vec2f) -> vec2f {
    let ndc = clip.xy / clip.w;
    return vec2f((ndc.x * 0.5 + 0.5) * size.x, (0.5 - ndc.y * 0.5) * size.y);
}

fn ps_in_bounds(texel: vec2i, size: vec2u) -> bool {
    return texel.x >= 0 && texel.y >= 0 && u32(texel.x) < size.x && u32(texel.y) < size.y;
}
