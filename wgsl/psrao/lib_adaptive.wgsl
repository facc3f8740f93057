// --adaptive (docs/march.md, "Directions where they are needed"): the pixels of
// one 16x16 workgroup count how many of them found their first direction
// occluded, and a pixel marches its others only where another one did. Both
// functions hold a barrier: every invocation of the workgroup calls them, none
// returns before.
var<workgroup> ps_first_hits: atomic<u32>;

// Zero the count: WGSL zero-initialises workgroup memory, but lavapipe handed
// it over with garbage in it (the counter read 1.55e9).
fn ps_tile_start(li: u32) {
    if (li == 0u) {
        atomicStore(&ps_first_hits, 0u);
    }
    workgroupBarrier();
}

// After every pixel's first direction (`hit`: it was occluded): how many of the
// tile's other pixels found theirs occluded.
fn ps_tile_others(hit: bool) -> u32 {
    if (hit) {
        atomicAdd(&ps_first_hits, 1u);
    }
    workgroupBarrier();
    return atomicLoad(&ps_first_hits) - select(0u, 1u, hit);
}
