// Composite pass (compute): the picture. "final" is the AO times a simple
// diffuse shading (ambient + Lambert, with the interpolated vertex normal of the
// triangle pass where SMOOTH, else the geometric one); the debug views show one
// buffer each. Only what the view reads is bound (defines, not branches).
//! include "lib_frame.wgsl"
//! include "lib_sampling.wgsl"
//!if READS_TRIANGLES
//! include "storage_{STORAGE}.wgsl"
//!endif

//!if READS_NORMAL
@group(0) @binding(21) var in_normal: texture_2d<f32>;
//!endif
//!if SMOOTH
@group(0) @binding(22) var in_shading_normal: texture_2d<f32>;
//!endif
//!if READS_AO
@group(0) @binding(33) var in_ao: texture_2d<f32>;
//!endif
//!if VIEW_BACK_DEPTH
@group(0) @binding(35) var in_back_normal: texture_2d<f32>;
//!endif
//!if VIEW_PEEL_DEPTH
//! include "lib_camera.wgsl"
//! include "lib_intersect.wgsl"
//! include "lib_mesh.wgsl"
@group(0) @binding(36) var in_peel_id: texture_2d<u32>;
//!endif
//!if VIEW_ITERATIONS
@group(0) @binding(34) var in_iterations: texture_2d<f32>;

// Heatmap ramp for x in [0, 1]: dark blue, cyan, yellow, red.
fn heat(x: f32) -> vec3f {
    let t = clamp(x, 0.0, 1.0);
    let c0 = vec3f(0.05, 0.05, 0.35);
    let c1 = vec3f(0.0, 0.75, 0.9);
    let c2 = vec3f(1.0, 0.9, 0.1);
    let c3 = vec3f(0.85, 0.05, 0.05);
    if (t < 1.0 / 3.0) { return mix(c0, c1, t * 3.0); }
    if (t < 2.0 / 3.0) { return mix(c1, c2, t * 3.0 - 1.0); }
    return mix(c2, c3, t * 3.0 - 2.0);
}
//!endif
@group(0) @binding(40) var out_color: texture_storage_2d<rgba8unorm, write>;

// A view depth on the depth view's scale: near white, far black.
fn depth_shade(w: f32) -> f32 {
    let span = max(ps_frame.depth_hi - ps_frame.depth_lo, 1e-30);
    return 1.0 - clamp((w - ps_frame.depth_lo) / span, 0.0, 1.0);
}

fn background(texel: vec2i) -> vec3f {
    let v = f32(texel.y) / f32(ps_image_size().y);
    return mix(vec3f(0.78, 0.82, 0.88), vec3f(0.52, 0.56, 0.62), v);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    let size = ps_image_size();  // the image's grid; the G-buffer is at texel + guard
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
    let gtexel = texel + ps_guard();
    var color = vec3f(0.0);
//!if READS_NORMAL
    let nz = textureLoad(in_normal, gtexel, 0);
    let covered = nz.w > 0.0;
//!endif
//!if READS_AO
    let ao = textureLoad(in_ao, texel, 0).x;
//!endif
//!if VIEW_FINAL
    if (covered) {
//!if SHADING
//!if SMOOTH
        // The shading normal on the camera's side of the surface, as the geometric
        // normal is (a two-sided surface seen from behind flips both).
        let sn = textureLoad(in_shading_normal, gtexel, 0).xyz;
        let ns = select(nz.xyz, select(sn, -sn, dot(sn, nz.xyz) < 0.0), dot(sn, sn) > 0.5);
        let lambert = max(dot(ns, ps_frame.light_dir.xyz), 0.0);
//!else
        let lambert = max(dot(nz.xyz, ps_frame.light_dir.xyz), 0.0);
//!endif
        var shade = ps_frame.ambient + (1.0 - ps_frame.ambient) * lambert;
//!else
        var shade = 1.0;
//!endif
//!if READS_AO
        shade *= ao;
//!endif
        // Display values, not sRGB-encoded: AO reads as it is computed.
        color = vec3f(0.92) * shade;
    } else {
        color = background(texel);
    }
//!endif
//!if VIEW_AO
    color = vec3f(select(1.0, ao, covered));
//!endif
//!if VIEW_NORMAL
    color = select(vec3f(0.0), nz.xyz * 0.5 + 0.5, covered);
//!endif
//!if VIEW_DEPTH
    color = vec3f(select(0.0, depth_shade(nz.w), covered));
//!endif
//!if VIEW_ITERATIONS
    // Hierarchical march: mean traversal iterations per direction, log scale
    // from 1 to the cap (--steps), so red is where the cap cuts rays short.
//!if AO_HALF
    let its = textureLoad(in_iterations, texel / 2, 0).x;  // the AO's half grid
//!else
    let its = textureLoad(in_iterations, texel, 0).x;
//!endif
    let level = log2(max(its, 1.0)) / log2(max(f32(ps_frame.steps), 2.0));
    color = select(background(texel) * 0.3, heat(level), covered);
//!endif
//!if VIEW_BACK_DEPTH
    // The back layer's view depth on the depth view's scale; red where the texel
    // has no back face of its closed mesh (open meshes, other objects behind).
//!if BACK_HALF
    let back = textureLoad(in_back_normal, gtexel >> vec2u(1u), 0);  // one per 2 x 2 block
//!else
    let back = textureLoad(in_back_normal, gtexel, 0);
//!endif
    let bv = depth_shade(back.w);
    color = select(select(vec3f(0.45, 0.1, 0.1), vec3f(bv), back.w > 0.0), background(texel) * 0.3, !covered);
//!endif
//!if VIEW_PEEL_DEPTH
    // The peel layer's triangle where the pixel's centre ray meets its plane, as a
    // view depth on the depth view's scale; dark blue where the texel has none.
    let peel = textureLoad(in_peel_id, gtexel, 0).x;
    var pv = -1.0;
    if (peel != 0u) {
        let hidden = ps_mesh_triangle(peel - 1u);
        let d = ps_camera_dir(vec2f(gtexel) + 0.5, vec2f(ps_frame.size), ps_frame.ray_x.xyz, ps_frame.ray_y.xyz, ps_frame.ray_z.xyz);
        let t = ps_intersect_plane(vec3f(0.0), d, hidden.v0, hidden.v1, hidden.v2);
        pv = select(-1.0, depth_shade(t * dot(d, ps_frame.ray_z.xyz)), t > 0.0);
    }
    color = select(select(vec3f(0.1, 0.1, 0.4), vec3f(pv), pv >= 0.0), background(texel) * 0.3, !covered);
//!endif
//!if VIEW_IDS
    let tri = ps_load_triangle(gtexel);
    if (tri.id != 0u) {
        let hsh = ps_pcg(tri.id);
        color = vec3f(f32(hsh & 255u), f32((hsh >> 8u) & 255u), f32((hsh >> 16u) & 255u)) / 255.0;
    }
//!endif
//!if VIEW_VERTEX
    // Like the thesis' figure 3.4: the stored vertex as a colour in the packing box.
    let tri = ps_load_triangle(gtexel);
    if (tri.id != 0u) {
        let v = array<vec3f, 3>(tri.v0, tri.v1, tri.v2)[{VERTEX_INDEX}];
        color = clamp((v - ps_frame.box_min.xyz) * ps_frame.box_inv_extent.xyz, vec3f(0.0), vec3f(1.0));
    }
//!endif
    textureStore(out_color, texel, vec4f(color, 1.0));
}
