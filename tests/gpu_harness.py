"""Run WGSL functions of the renderer over arrays of inputs in one compute dispatch.

A harness shader is the *renderer's own* WGSL source of a file, as the passes
compile it (``preprocess(name, defines).code``), followed by a small kernel:
``h_kernel(i)`` reads element ``i`` of an input buffer of raw u32 words and writes
raw u32 words, so results come back bit for bit (no NaN canonicalisation, no
float conversion on the way). Pipelines are cached per (source, kernel).

Naive variants (tests/naive_variants.py) go through the same path with one
function of the source swapped by :func:`replace_function`.
"""

from __future__ import annotations

import re
from functools import cache

import numpy as np

from wgpu_psrao.shaders import preprocess

_PRELUDE = """
// ---- harness (tests/gpu_harness.py) ----
@group(0) @binding(100) var<storage, read> h_in: array<u32>;
@group(0) @binding(101) var<storage, read_write> h_out: array<u32>;
const H_NIN: u32 = {nin}u;
const H_NOUT: u32 = {nout}u;
fn h_u(i: u32, j: u32) -> u32 {{ return h_in[i * H_NIN + j]; }}
fn h_f(i: u32, j: u32) -> f32 {{ return bitcast<f32>(h_in[i * H_NIN + j]); }}
fn h_v2(i: u32, j: u32) -> vec2f {{ return vec2f(h_f(i, j), h_f(i, j + 1u)); }}
fn h_v3(i: u32, j: u32) -> vec3f {{ return vec3f(h_f(i, j), h_f(i, j + 1u), h_f(i, j + 2u)); }}
fn h_put_u(i: u32, j: u32, v: u32) {{ h_out[i * H_NOUT + j] = v; }}
fn h_put_f(i: u32, j: u32, v: f32) {{ h_out[i * H_NOUT + j] = bitcast<u32>(v); }}
fn h_put_v3(i: u32, j: u32, v: vec3f) {{
    h_put_f(i, j, v.x); h_put_f(i, j + 1u, v.y); h_put_f(i, j + 2u, v.z);
}}
{kernel}
@compute @workgroup_size(64)
fn h_main(@builtin(global_invocation_id) gid: vec3u, @builtin(num_workgroups) nwg: vec3u) {{
    let i = gid.x + gid.y * nwg.x * 64u;
    if (i * H_NOUT >= arrayLength(&h_out)) {{
        return;
    }}
    h_kernel(i);
}}
"""


def library_source(name: str, defines: dict | None = None) -> str:
    """The full WGSL text of a shader file with its includes, as the renderer compiles it."""
    return preprocess(name, defines or {}).code


def replace_function(code: str, fn_name: str, new_text: str) -> str:
    """Swap the definition of WGSL function ``fn_name`` in ``code`` for ``new_text``."""
    m = re.search(rf"^fn {re.escape(fn_name)}\s*\(", code, flags=re.M)
    if m is None:
        raise KeyError(fn_name)
    start = code.index("{", m.end())
    depth, k = 0, start
    while True:
        if code[k] == "{":
            depth += 1
        elif code[k] == "}":
            depth -= 1
            if depth == 0:
                break
        k += 1
    return code[: m.start()] + new_text.strip() + "\n" + code[k + 1 :]


def _device():
    from wgpu_psrao.gpu import get_context

    return get_context().device


@cache
def _pipeline(code: str):
    dev = _device()
    module = dev.create_shader_module(label="psrao:test-harness", code=code)
    return dev.create_compute_pipeline(
        label="psrao:test-harness",
        layout="auto",
        compute={"module": module, "entry_point": "h_main"},
    )


def as_words(x) -> np.ndarray:
    """float32 / uint32 / int32 array -> its raw uint32 words (same shape)."""
    a = np.ascontiguousarray(x)
    if a.dtype == np.float64:
        a = a.astype(np.float32)
    if a.dtype in (np.int64, np.uint64):
        a = a.astype(np.uint32)
    assert a.dtype.itemsize == 4, a.dtype
    return a.view(np.uint32)


def run(source: str, kernel: str, inputs: np.ndarray, nout: int) -> np.ndarray:
    """Run ``kernel`` (WGSL defining ``fn h_kernel(i: u32)``) after ``source``.

    ``inputs``: (n, nin) array of 4-byte values (float32 or uint32); returns the
    (n, nout) uint32 words the kernel wrote. View as float32 with ``.view(np.float32)``.
    """
    import wgpu

    words = as_words(inputs)
    if words.ndim == 1:
        words = words[:, None]
    n, nin = words.shape
    code = source + _PRELUDE.format(nin=nin, nout=nout, kernel=kernel)
    pipe = _pipeline(code)
    dev = _device()
    usage = wgpu.BufferUsage
    b_in = dev.create_buffer_with_data(
        data=np.ascontiguousarray(words).tobytes() + b"\0" * 16, usage=usage.STORAGE
    )
    nbytes = max(n * nout * 4, 16)
    b_out = dev.create_buffer(size=nbytes, usage=usage.STORAGE | usage.COPY_SRC)
    bg = dev.create_bind_group(
        layout=pipe.get_bind_group_layout(0),
        entries=[
            {"binding": 100, "resource": {"buffer": b_in, "offset": 0, "size": b_in.size}},
            {"binding": 101, "resource": {"buffer": b_out, "offset": 0, "size": n * nout * 4}},
        ],
    )
    groups = (n + 63) // 64
    gx = min(groups, 32768)
    gy = (groups + gx - 1) // gx
    enc = dev.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    cp.dispatch_workgroups(gx, gy, 1)
    cp.end()
    dev.queue.submit([enc.finish()])
    out = np.frombuffer(dev.queue.read_buffer(b_out), dtype=np.uint32)[: n * nout].copy()
    b_in.destroy()
    b_out.destroy()
    return out.reshape(n, nout)


def run_lib(
    name: str, kernel: str, inputs: np.ndarray, nout: int, defines=None, swap=None
) -> np.ndarray:
    """:func:`run` on the renderer's source of ``name``; ``swap``: {fn: naive WGSL} to swap in."""
    src = library_source(name, defines)
    for fn, text in (swap or {}).items():
        src = replace_function(src, fn, text)
    return run(src, kernel, inputs, nout)


def f32(words: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(words).view(np.float32)


def available() -> bool:
    try:
        _device()
    except Exception:
        return False
    return True


# ----------------------------------------------------------------- function wrappers
# One wrapper per shader function under test; ``swap`` runs a naive variant.

K_INTERSECT = """
fn h_kernel(i: u32) {
    h_put_f(i, 0u, ps_intersect_triangle(h_v3(i, 0u), h_v3(i, 3u), h_v3(i, 6u), h_v3(i, 9u),
                                         h_v3(i, 12u), h_f(i, 15u)));
}
"""


def intersect(o, d, p0, p1, p2, t_max, swap=None) -> np.ndarray:
    """ps_intersect_triangle per row: t (float32), -1 = miss."""
    o, d, p0, p1, p2 = (np.asarray(v, np.float32).reshape(-1, 3) for v in (o, d, p0, p1, p2))
    n = max(len(o), len(d), len(p0), len(p1), len(p2))
    tm = np.broadcast_to(np.asarray(t_max, np.float32), (n,))[:, None]
    args = [np.broadcast_to(v, (n, 3)) for v in (o, d, p0, p1, p2)]
    inp = np.concatenate([*args, tm], axis=1).astype(np.float32)
    return f32(run_lib("lib_intersect.wgsl", K_INTERSECT, inp, 1, swap=swap))[:, 0]


K_NORMAL = """
fn h_kernel(i: u32) {
    h_put_v3(i, 0u, ps_triangle_normal(h_v3(i, 0u), h_v3(i, 3u), h_v3(i, 6u)));
    h_put_f(i, 3u, ps_intersect_plane(h_v3(i, 9u), h_v3(i, 12u), h_v3(i, 0u), h_v3(i, 3u),
                                      h_v3(i, 6u)));
}
"""


def triangle_normal_and_plane(p0, p1, p2, o, d, swap=None):
    args = [np.asarray(v, np.float32).reshape(-1, 3) for v in (p0, p1, p2, o, d)]
    n = max(len(a) for a in args)
    inp = np.concatenate([np.broadcast_to(a, (n, 3)) for a in args], axis=1)
    out = f32(run_lib("lib_intersect.wgsl", K_NORMAL, inp, 4, swap=swap))
    return out[:, :3], out[:, 3]


K_QUANT = """
fn h_kernel(i: u32) {
    let k = h_u(i, 1u);
    let q = ps_quantize(h_f(i, 0u), k);
    h_put_u(i, 0u, q);
    h_put_f(i, 1u, ps_dequantize(q, k));
}
"""


def quantize(x, k, swap=None):
    """ps_quantize / ps_dequantize per element: (q uint32, decoded float32)."""
    x = np.asarray(x, np.float32).ravel()
    kk = np.broadcast_to(np.asarray(k, np.uint32), x.shape)
    inp = np.stack([x.view(np.uint32), kk], axis=1)
    out = run_lib("lib_pack.wgsl", K_QUANT, inp, 2, swap=swap)
    return out[:, 0], f32(out[:, 1])


K_PACK = """
fn h_kernel(i: u32) {
    let bits = vec3u(h_u(i, 12u), h_u(i, 13u), h_u(i, 14u));
    let w = ps_pack_vertex(h_v3(i, 0u), h_v3(i, 3u), h_v3(i, 6u), bits);
    h_put_u(i, 0u, w);
    h_put_v3(i, 1u, ps_unpack_vertex(w, h_v3(i, 3u), h_v3(i, 9u), bits));
}
"""


def pack(p, box_min, inv_extent, extent, bits, swap=None):
    """ps_pack_vertex then ps_unpack_vertex: (words uint32 (n,), decoded float32 (n, 3))."""
    p = np.asarray(p, np.float32).reshape(-1, 3)
    n = len(p)
    cols = [
        np.broadcast_to(np.asarray(v, np.float32), (n, 3)) for v in (box_min, inv_extent, extent)
    ]
    b = np.broadcast_to(np.asarray(bits, np.uint32), (n, 3))
    inp = np.concatenate([as_words(p), *(as_words(np.ascontiguousarray(c)) for c in cols), b], 1)
    out = run_lib("lib_pack.wgsl", K_PACK, inp, 4, swap=swap)
    return out[:, 0], f32(np.ascontiguousarray(out[:, 1:]))


K_ONB = """
fn h_kernel(i: u32) {
    let m = ps_onb(h_v3(i, 0u));
    h_put_v3(i, 0u, m[0]);
    h_put_v3(i, 3u, m[1]);
    h_put_v3(i, 6u, m[2]);
}
"""


def onb(n, swap=None) -> np.ndarray:
    """ps_onb per row: (n, 3, 3) float32, [:, 0] tangent, [:, 1] bitangent, [:, 2] normal."""
    n = np.asarray(n, np.float32).reshape(-1, 3)
    return f32(run_lib("lib_math.wgsl", K_ONB, n, 9, swap=swap)).reshape(-1, 3, 3)


K_SAMPLING = """
fn h_kernel(i: u32) {
    let x = h_u(i, 0u);
    let y = h_u(i, 1u);
    h_put_u(i, 0u, ps_pcg(x));
    h_put_f(i, 1u, ps_unit(x));
    let u = vec2f(ps_unit(x), ps_unit(y));
    h_put_v3(i, 2u, ps_cosine_hemisphere(u));
    let r = ps_r2(x, vec2u(y, h_u(i, 2u)));
    h_put_f(i, 5u, r.x);
    h_put_f(i, 6u, r.y);
    h_put_u(i, 7u, ps_hash3(x, y, h_u(i, 2u)));
}
"""


def sampling(x, y, z=0, swap=None) -> dict:
    """ps_pcg(x), ps_unit(x), ps_cosine_hemisphere(unit(x), unit(y)), ps_r2(x, (y, z)), hash3."""
    x = np.asarray(x, np.uint32).ravel()
    y = np.broadcast_to(np.asarray(y, np.uint32), x.shape)
    z = np.broadcast_to(np.asarray(z, np.uint32), x.shape)
    out = run_lib("lib_sampling.wgsl", K_SAMPLING, np.stack([x, y, z], 1), 8, swap=swap)
    fo = f32(out)
    return {
        "pcg": out[:, 0],
        "unit": fo[:, 1],
        "dir": fo[:, 2:5],
        "r2": fo[:, 5:7],
        "hash3": out[:, 7],
    }


K_SHIFT = """
fn h_kernel(i: u32) {
    let s = ps_pixel_shift(vec2u(h_u(i, 0u), h_u(i, 1u)), h_u(i, 2u), h_u(i, 3u));
    h_put_u(i, 0u, s.x);
    h_put_u(i, 1u, s.y);
}
"""


def pixel_shift(gx, gy, seed, mode) -> np.ndarray:
    """ps_pixel_shift per pixel (gx, gy) with ``seed`` and noise ``mode``: (n, 2) u32."""
    gx = np.asarray(gx, np.uint32).ravel()
    cols = [np.broadcast_to(np.asarray(v, np.uint32), gx.shape) for v in (gy, seed, mode)]
    return run_lib("lib_sampling.wgsl", K_SHIFT, np.stack([gx, *cols], 1), 2)


K_DISK = """
fn h_kernel(i: u32) {
    let u = h_v2(i, 0u);
    let d = ps_concentric_disk(u);
    h_put_f(i, 0u, d.x);
    h_put_f(i, 1u, d.y);
    h_put_v3(i, 2u, ps_cosine_hemisphere(u));
}
"""


def disk(u, swap=None):
    """ps_concentric_disk and ps_cosine_hemisphere at float32 points u (n, 2)."""
    out = f32(
        run_lib("lib_sampling.wgsl", K_DISK, np.asarray(u, np.float32).reshape(-1, 2), 5, swap=swap)
    )
    return out[:, :2], out[:, 2:5]


K_CAMERA = """
fn h_kernel(i: u32) {
    let size = vec2u(h_u(i, 2u), h_u(i, 3u));
    let d = ps_camera_dir(h_v2(i, 0u), vec2f(size), h_v3(i, 4u), h_v3(i, 7u), h_v3(i, 10u));
    h_put_v3(i, 0u, d);
    let t = vec2i(bitcast<i32>(h_u(i, 13u)), bitcast<i32>(h_u(i, 14u)));
    h_put_u(i, 3u, select(0u, 1u, ps_in_bounds(t, size)));
}
"""


def camera_dir(px, size, rx, ry, rz, texel=None, swap=None):
    """ps_camera_dir (n, 3) and ps_in_bounds(texel, size) (n,) bool."""
    px = np.asarray(px, np.float32).reshape(-1, 2)
    n = len(px)
    size = np.broadcast_to(np.asarray(size, np.uint32), (n, 2))
    vecs = [np.broadcast_to(np.asarray(v, np.float32), (n, 3)) for v in (rx, ry, rz)]
    tex = np.zeros((n, 2), np.int32) if texel is None else np.asarray(texel, np.int32).reshape(n, 2)
    inp = np.concatenate(
        [as_words(px), size, *(as_words(np.ascontiguousarray(v)) for v in vecs), as_words(tex)], 1
    )
    out = run_lib("lib_camera.wgsl", K_CAMERA, inp, 4, swap=swap)
    return f32(np.ascontiguousarray(out[:, :3])), out[:, 3] == 1


# The march of the AO pass: its own functions, compiled from ao_pass.wgsl itself
# (the kernel is a second entry point; the auto layout only binds what it uses).
K_MARCH = """
fn h_kernel(i: u32) {
    let size = vec2f(h_v2(i, 4u));
    let a = h_v2(i, 0u);
    let b = h_v2(i, 2u);
    let f = ps_clip_to_rect(a, b, size);
    h_put_f(i, 0u, f);
    let e = a + (b - a) * f;
    h_put_f(i, 1u, e.x);
    h_put_f(i, 2u, e.y);
    let clip = vec4f(h_v3(i, 6u), h_f(i, 9u));
    let s = ps_clip_to_pixel(clip, size);
    h_put_f(i, 3u, s.x);
    h_put_f(i, 4u, s.y);
}
"""


def march_clip(a, b, size, clip=None, storage="float", swap=None):
    """ps_clip_to_rect(a, b, size) -> (f, clipped end); ps_clip_to_pixel(clip, size) (n, 2)."""
    a = np.asarray(a, np.float32).reshape(-1, 2)
    n = len(a)
    b = np.broadcast_to(np.asarray(b, np.float32), (n, 2))
    sz = np.broadcast_to(np.asarray(size, np.float32), (n, 2))
    cl = np.zeros((n, 4), np.float32) + np.float32([0, 0, 0, 1]) if clip is None else clip
    cl = np.broadcast_to(np.asarray(cl, np.float32), (n, 4))
    inp = np.concatenate([a, b, sz, cl], 1).astype(np.float32)
    defines = {"STORAGE": storage.replace("-", "_")}
    out = f32(run_lib("ao_pass.wgsl", K_MARCH, inp, 5, defines=defines, swap=swap))
    return out[:, 0], out[:, 1:3], out[:, 3:5]
