// Back layer pass, compute (--layers 2 --back-pass compute; docs/march.md): the
// same layer as the raster back pass (triangle_pass.wgsl with BACK: per pixel the
// nearest back face strictly behind the front layer that belongs to the front
// triangle's closed mesh), found by rasterizing in compute: one invocation per
// triangle tests the pixel centres inside its screen bounds; a triangle with more
// than BIG_PIXELS of them is listed instead and its pixels are shared by every
// invocation of a second dispatch (one lane walking a wall's 18,000 would hold up
// the pass). With ATOMIC64 (the device has 64-bit atomics) three dispatches:
//   depth_main, depth_big     the nearest candidate per pixel: atomicMax of
//                             (depth bits, complement of the triangle index), so
//                             at equal depth the lowest index wins, as the
//                             raster keeps the first drawn; the first dispatch
//                             lists the big triangles,
//   resolve_main              per pixel, the winner written in the storage mode's
//                             textures, word for word what the raster's fragment
//                             stage writes.
// Without it five: depth_main and depth_big keep the depth alone, then
// winner_main and winner_big the lowest index among the candidates at it.
// Every result is an atomic maximum, so the order in which the invocations run
// (and list) changes nothing: the layer is deterministic.
// Why: on a CPU adapter a raster pass pays per triangle (vertex, setup, binning)
// whether or not it covers a pixel centre; the bunny's 69,666 triangles cost the
// second raster pass as much as the first. Here a triangle that covers no pixel
// centre costs its three vertex fetches and a bounds test.
//! include "lib_frame.wgsl"
//! include "lib_mesh.wgsl"
//! include "lib_pack.wgsl"
//! include "lib_surface.wgsl"
//! include "storage_{STORAGE}.wgsl"
//! include "lib_store.wgsl"

// Per triangle: 0 open mesh, else 2 (mesh + 1) + 1 if wound inward (solids.py).
@group(0) @binding(5) var<storage, read> ps_tri_solid: array<u32>;
@group(0) @binding(6) var ps_front_depth: texture_depth_2d;
// Per render-grid pixel, cleared to 0 before the pass: the candidate depth's bits
// (depth >= 0, so its bits order as the floats do) and the winner's complement;
// with 64-bit atomics both in one word (depth high), kept in one phase.
//!if ATOMIC64
@group(0) @binding(40) var<storage, read_write> ps_back_key: array<atomic<u64>>;
//!else
@group(0) @binding(40) var<storage, read_write> ps_back_depth: array<atomic<u32>>;
@group(0) @binding(41) var<storage, read_write> ps_back_winner: array<atomic<u32>>;
//!endif
// The big triangles: [0] their count (cleared before the pass), then their indices.
@group(0) @binding(42) var<storage, read_write> ps_back_big: array<atomic<u32>>;

//!if PEEL
// The peel layer (--layers 3, PEEL): per pixel the nearest triangle of any mesh
// (a closed one's front faces, an open one's either) behind the pixel's solid: behind the back layer's plane (its
// point, w = 1) where there is one, else behind the front depth. Not the front
// or the back triangle (the back plane's depth at the centre is the stored
// triangle's, rounded or quantized). Stored as its id (+ 1): the march tests it
// exactly, against the mesh, so a poor choice can only miss an occluder, never
// add one.
//! include "lib_back.wgsl"
//!if BACK_HALF
@group(0) @binding(20) var in_position: texture_2d<f32>;  // lib_back.wgsl's mesh check
//!endif
@group(0) @binding(24) var in_back_ids: texture_2d<u32>;
@group(0) @binding(53) var out_peel_id: texture_storage_2d<r32uint, write>;

// Where the pixel's solid ends along its centre ray, as a reverse-Z depth (smaller:
// farther): the back plane's point projected, else the front layer's depth.
fn solid_end(texel: vec2i) -> f32 {
    let bp = ps_back_point(texel);
    if (bp.w != 0.0) {
        let c = ps_frame.view_proj * vec4f(bp.xyz, 1.0);
        return c.z / c.w;
    }
    return textureLoad(ps_front_depth, texel, 0);
}

fn back_id(texel: vec2i) -> u32 {
    let v = textureLoad(in_back_ids, ps_back_texel(texel), 0);
//!if STORAGE_PACKED
    return v.w;
//!else
    return v.x;
//!endif
}
//!else
// The back layer's storage, id and plane: lib_store.wgsl (STORE_BACK).
//!endif

const PHASE_DEPTH: u32 = 0u;
const PHASE_WINNER: u32 = 1u;
// A triangle with more pixel centres in its bounds is big (shared by all lanes
// of the big dispatches, as many as passes/triangle.py dispatches).
const BIG_PIXELS: u32 = 2048u;

// What the small dispatches do with a big triangle: the depth phase lists it, the
// winner phase skips it (listed already); the big dispatches walk it.
const BIG_LIST: u32 = 0u;
const BIG_SKIP: u32 = 1u;
const BIG_WALK: u32 = 2u;

// The pixel centres of one triangle an invocation tests: `first`, `first + stride`, ...
struct Walk {
    first: u32,
    stride: u32,
    big: u32,  // BIG_LIST, BIG_SKIP or BIG_WALK
}

// The grid this pass finds its layer on: the render grid, or with HALF_GRID (the
// back layer with --back-resolution half) one cell per 2 x 2 block of render
// texels, tested at the centre of the block's first texel.
fn grid_size() -> vec2u {
//!if HALF_GRID
    return ps_half_grid_size();
//!else
    return ps_frame.size;
//!endif
}

// The render texel a grid cell is tested at (its block's first).
fn grid_texel(cell: vec2i) -> vec2i {
//!if HALF_GRID
    return cell * 2;
//!else
    return cell;
//!endif
}

// Clip space -> (x, y, depth) on the grid (render-grid pixels of ``size``, y down as
// the raster's framebuffer; with HALF_GRID halved, so that cell x's centre x + 0.5
// is render texel 2x's centre 2x + 0.5: an affine map, under which the edge
// functions' signs and the interpolated depth stay as they were).
fn to_pixel(c: vec4f, size: vec2f) -> vec3f {
    let ndc = c.xyz / c.w;
    let p = vec2f((ndc.x * 0.5 + 0.5) * size.x, (0.5 - ndc.y * 0.5) * size.y);
//!if HALF_GRID
    return vec3f(p * 0.5 + 0.25, ndc.z);
//!else
    return vec3f(p, ndc.z);
//!endif
}

// One triangle (all vertices in front of the near plane, given as to_pixel
// gives them) over the pixel centres inside its bounds: a centre on an edge
// counts for both triangles sharing it, so a closed mesh leaves no crack (the
// raster's fill rule gives it to one; the depth test then keeps the nearer, as here).
fn raster(p0: vec3f, p1: vec3f, p2: vec3f, t: u32, mesh: u32, flipped: bool, phase: u32, walk: Walk) {
    let size = vec2f(grid_size());
    let area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    // The raster's front_facing with y down; the layer keeps the mesh's back faces
    // in its own winding (the fragment stage's front_facing == flipped).
//!if PEEL
    // A closed mesh's faces a ray enters it by (behind one solid the next surface
    // is another's front face, or an open mesh's either face): its back faces
    // would be found only inside another solid (intersecting meshes), and there
    // a miss leaves the ray open, as without the peel layer.
    if (!(area != 0.0) || (mesh != 0u && (area < 0.0) == flipped)) {
        return;
    }
//!else
    if (!(area != 0.0) || (area < 0.0) != flipped) {
        return;
    }
//!endif
    // Pixel centres x + 0.5 in [min, max]: most small triangles hold none.
    let lo = max(ceil(min(p0.xy, min(p1.xy, p2.xy)) - 0.5), vec2f(0.0));
    let hi = min(floor(max(p0.xy, max(p1.xy, p2.xy)) - 0.5), size - 1.0);
    if (any(lo > hi)) {
        return;
    }
    let s = sign(area);
    let inv = 1.0 / area;
    let nx = u32(hi.x - lo.x) + 1u;
    let count = nx * (u32(hi.y - lo.y) + 1u);
    for (var k = walk.first; k < count; k += walk.stride) {
        {
            let x = i32(lo.x) + i32(k % nx);
            let y = i32(lo.y) + i32(k / nx);
            let q = vec2f(f32(x) + 0.5, f32(y) + 0.5);
            // Edge functions, each opposite its vertex; all of the area's sign inside.
            let e0 = (p2.x - p1.x) * (q.y - p1.y) - (p2.y - p1.y) * (q.x - p1.x);
            let e1 = (p0.x - p2.x) * (q.y - p2.y) - (p0.y - p2.y) * (q.x - p2.x);
            let e2 = (p1.x - p0.x) * (q.y - p0.y) - (p1.y - p0.y) * (q.x - p0.x);
            if (!(e0 * s >= 0.0 && e1 * s >= 0.0 && e2 * s >= 0.0)) {
                continue;
            }
            // Depth is affine in screen space (as the raster interpolates it).
            let z = (e0 * p0.z + e1 * p1.z + e2 * p2.z) * inv;
            let texel = grid_texel(vec2i(x, y));
//!if PEEL
            if (!(z >= 0.0 && z < solid_end(texel)) || t + 1u == ps_load_id(texel) || t + 1u == back_id(texel)) {
                continue;
            }
//!else
            // reverse-Z: behind is smaller; the front face itself is equal
            if (!(z >= 0.0 && z < textureLoad(ps_front_depth, texel, 0))) {
                continue;
            }
            // Not the front triangle itself: where it is a back face (the eye inside
            // its mesh) this pass's depth of it can round below the raster's.
            let front = ps_load_id(texel);
            if (front == 0u || front == t + 1u || (ps_tri_solid[front - 1u] >> 1u) != mesh) {
                continue;
            }
//!endif
            let i = u32(y) * grid_size().x + u32(x);
//!if ATOMIC64
            atomicMax(&ps_back_key[i], (u64(bitcast<u32>(z)) << 32u) | u64(~t));
//!else
            if (phase == PHASE_DEPTH) {
                atomicMax(&ps_back_depth[i], bitcast<u32>(z));
            } else if (atomicLoad(&ps_back_depth[i]) == bitcast<u32>(z)) {
                atomicMax(&ps_back_winner[i], ~t);
            }
//!endif
        }
    }
}

// Whether a small dispatch leaves a triangle to the big ones: when its bounds
// hold more than BIG_PIXELS pixel centres (the bounds of both sub-triangles of a
// clipped one). The list has room for every triangle (passes/triangle.py).
fn leave_to_big(t: u32, lo_px: vec2f, hi_px: vec2f, walk: Walk) -> bool {
    if (walk.big == BIG_WALK) {
        return false;
    }
    let size = vec2f(grid_size());
    let l = max(ceil(lo_px - 0.5), vec2f(0.0));
    let h = min(floor(hi_px - 0.5), size - 1.0);
    if (any(l > h) || (h.x - l.x + 1.0) * (h.y - l.y + 1.0) <= f32(BIG_PIXELS)) {
        return false;
    }
    if (walk.big == BIG_LIST) {
        atomicStore(&ps_back_big[atomicAdd(&ps_back_big[0], 1u) + 1u], t);
    }
    return true;
}

// Triangle t, clipped to the near plane (w - z >= 0, which holds exactly where
// w >= near > 0: camera.py's reverse-Z projection), as one or two triangles.
fn triangle(t: u32, phase: u32, walk: Walk) {
    if (3u * t + 2u >= arrayLength(&ps_indices)) {
        return;
    }
//!if PEEL
    // any mesh: a closed one's front faces (mesh != 0), an open one's both
    let code = ps_tri_solid[t];
    let mesh = code >> 1u;
    let flipped = (code & 1u) == 1u;
//!else
    let code = ps_tri_solid[t];
    if (code == 0u) {
        return;  // an open mesh has no back layer
    }
    let mesh = code >> 1u;
    let flipped = (code & 1u) == 1u;
//!endif
    let c0 = ps_frame.view_proj * vec4f(ps_mesh_vertex(ps_indices[3u * t]), 1.0);
    let c1 = ps_frame.view_proj * vec4f(ps_mesh_vertex(ps_indices[3u * t + 1u]), 1.0);
    let c2 = ps_frame.view_proj * vec4f(ps_mesh_vertex(ps_indices[3u * t + 2u]), 1.0);
    let d = vec3f(c0.w - c0.z, c1.w - c1.z, c2.w - c2.z);
    let size = vec2f(ps_frame.size);
    if (all(d >= vec3f(0.0))) {
        // the common case, without the clipper's local array
        let p0 = to_pixel(c0, size);
        let p1 = to_pixel(c1, size);
        let p2 = to_pixel(c2, size);
        let lo = min(p0.xy, min(p1.xy, p2.xy));
        if (!leave_to_big(t, lo, max(p0.xy, max(p1.xy, p2.xy)), walk)) {
            raster(p0, p1, p2, t, mesh, flipped, phase, walk);
        }
        return;
    }
    if (!any(d >= vec3f(0.0))) {
        return;  // wholly in front of the near plane
    }
    // Sutherland-Hodgman against one plane: 3 or 4 vertices, in order, in pixels.
    let c = array<vec4f, 3>(c0, c1, c2);
    var poly: array<vec3f, 4>;
    var n = 0u;
    var lo = size;
    var hi = vec2f(0.0);
    for (var k = 0u; k < 3u; k++) {
        let a = c[k];
        let b = c[(k + 1u) % 3u];
        let da = d[k];
        let db = d[(k + 1u) % 3u];
        if (da >= 0.0) {
            poly[n] = to_pixel(a, size);
            n++;
        }
        if ((da >= 0.0) != (db >= 0.0)) {
            poly[n] = to_pixel(a + (b - a) * (da / (da - db)), size);
            n++;
        }
    }
    for (var k = 0u; k < n; k++) {
        lo = min(lo, poly[k].xy);
        hi = max(hi, poly[k].xy);
    }
    if (leave_to_big(t, lo, hi, walk)) {
        return;
    }
    raster(poly[0], poly[1], poly[2], t, mesh, flipped, phase, walk);
    if (n == 4u) {
        raster(poly[0], poly[2], poly[3], t, mesh, flipped, phase, walk);
    }
}

// The triangle of an invocation: dispatches are at most 65535 groups wide, so
// more than 64 x 65535 triangles take rows of groups.
fn triangle_of(gid: vec3u, groups: vec3u) -> u32 {
    return gid.x + gid.y * groups.x * 64u;
}

// Every big triangle, its pixel centres dealt out over the dispatch's lanes.
fn big(gid: vec3u, groups: vec3u, phase: u32) {
    let lanes = groups.x * 64u;
    let n = min(atomicLoad(&ps_back_big[0]), arrayLength(&ps_back_big) - 1u);
    for (var i = 0u; i < n; i++) {
        triangle(atomicLoad(&ps_back_big[i + 1u]), phase, Walk(gid.x, lanes, BIG_WALK));
    }
}

@compute @workgroup_size(64)
fn depth_main(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    triangle(triangle_of(gid, groups), PHASE_DEPTH, Walk(0u, 1u, BIG_LIST));
}

@compute @workgroup_size(64)
fn depth_big(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    big(gid, groups, PHASE_DEPTH);
}

@compute @workgroup_size(64)
fn winner_main(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    triangle(triangle_of(gid, groups), PHASE_WINNER, Walk(0u, 1u, BIG_SKIP));
}

@compute @workgroup_size(64)
fn winner_big(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) groups: vec3u) {
    big(gid, groups, PHASE_WINNER);
}

@compute @workgroup_size(8, 8)
fn resolve_main(@builtin(global_invocation_id) gid: vec3u) {
    let size = grid_size();
    if (gid.x >= size.x || gid.y >= size.y) {
        return;
    }
    let texel = vec2i(gid.xy);
//!if ATOMIC64
    let won = u32(atomicLoad(&ps_back_key[gid.y * size.x + gid.x]) & u64(0xffffffffu));
//!else
    let won = atomicLoad(&ps_back_winner[gid.y * size.x + gid.x]);
//!endif
//!if PEEL
    textureStore(out_peel_id, texel, vec4u(select(0u, ~won + 1u, won != 0u)));
//!else
    var tri = ps_empty_tri();
    if (won != 0u) {
        tri = ps_mesh_triangle(~won);
    }
    ps_store_back_layer(texel, vec2u(grid_texel(texel)), tri);
//!endif
}
