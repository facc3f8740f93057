// Timestamp probe (compute): a known amount of busy work, to check once per
// device that GPU timestamps bracket what a pass really costs (timestamps.py).
// The iteration count comes from a storage buffer (lavapipe inlines uniform loop
// bounds and recompiles per dispatch: lib_frame.wgsl); the result is stored so
// the loop cannot be optimized away.
//! include "lib_sampling.wgsl"

@group(0) @binding(0) var<storage, read> probe_iterations: array<u32>;
@group(0) @binding(1) var<storage, read_write> probe_sink: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3u) {
    var x = gid.x;
    let n = probe_iterations[0];
    for (var i = 0u; i < n; i++) {
        x = ps_pcg(x ^ i);
    }
    probe_sink[gid.x] = x;
}
