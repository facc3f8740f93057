"""Each host-shared struct is defined once (structs.py); its numpy dtype must match the
layout WGSL gives it. Checked on the GPU: a shader reads every field back as raw bits."""

from __future__ import annotations

import numpy as np
import pytest

from wgpu_psrao.shaders import preprocess
from wgpu_psrao.structs import _TYPES, ALL_STRUCTS, type_info

pytestmark = pytest.mark.gpu


def _component_exprs(spec):
    exprs = []
    for name, ftype, _ in spec.fields:
        if ftype.startswith("array<"):
            n, count = type_info(ftype)[3]
            exprs += [f"bitcast<u32>(s.{name}[{i}][{c}])" for i in range(n) for c in range(count)]
            continue
        count = _TYPES[ftype][3]
        if ftype.startswith("atomic"):
            exprs.append(f"bitcast<u32>(atomicLoad(&s.{name}))")
        elif ftype == "mat4x4f":
            exprs += [f"bitcast<u32>(s.{name}[{c}][{r}])" for c in range(4) for r in range(4)]
        elif count == 1:
            exprs.append(f"bitcast<u32>(s.{name})")
        else:
            exprs += [f"bitcast<u32>(s.{name}[{i}])" for i in range(count)]
    return exprs


@pytest.mark.parametrize("spec", ALL_STRUCTS, ids=lambda s: s.name)
def test_struct_layout_matches_wgsl(spec):
    import wgpu

    from wgpu_psrao.gpu import get_context

    device = get_context().device
    exprs = _component_exprs(spec)
    body = "\n".join(f"    out[{i}] = {e};" for i, e in enumerate(exprs))
    # a struct with atomics lives in a read_write storage buffer (as the AO pass binds it)
    atomic = any(t.startswith("atomic") for _, t, _ in spec.fields)
    space = "storage, read_write" if atomic else "uniform"
    code = (
        preprocess("structs.wgsl").code
        + f"@group(0) @binding(0) var<{space}> s: {spec.name};\n"
        + "@group(0) @binding(1) var<storage, read_write> out: array<u32>;\n"
        + f"@compute @workgroup_size(1)\nfn main() {{\n{body}\n}}\n"
    )
    # every 32-bit word of the buffer gets its own pattern (finite floats: < 2^30)
    words = (
        np.arange(1, spec.dtype.itemsize // 4 + 1, dtype=np.uint32) * np.uint32(2654435761)
    ) >> 2
    buf = np.frombuffer(words.tobytes(), dtype=spec.dtype)[0]
    expected = []
    for name, _, _ in spec.fields:
        expected += list(np.ascontiguousarray(buf[name]).view(np.uint32).reshape(-1))
    usage = wgpu.BufferUsage.STORAGE if atomic else wgpu.BufferUsage.UNIFORM
    ubuf = device.create_buffer_with_data(data=buf.tobytes(), usage=usage)
    obuf = device.create_buffer(
        size=4 * len(exprs), usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC
    )
    pipe = device.create_compute_pipeline(
        layout="auto",
        compute={"module": device.create_shader_module(code=code), "entry_point": "main"},
    )
    bg = device.create_bind_group(
        layout=pipe.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": ubuf, "offset": 0, "size": ubuf.size}},
            {"binding": 1, "resource": {"buffer": obuf, "offset": 0, "size": obuf.size}},
        ],
    )
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipe)
    cp.set_bind_group(0, bg)
    cp.dispatch_workgroups(1)
    cp.end()
    device.queue.submit([enc.finish()])
    got = np.frombuffer(device.queue.read_buffer(obuf), dtype=np.uint32)
    assert spec.dtype.itemsize % 16 == 0
    assert list(got) == [int(x) for x in expected]


def test_wgsl_text_and_dtype_agree_on_offsets():
    for spec in ALL_STRUCTS:
        fields, size = spec.layout()
        assert spec.dtype.itemsize == size
        for name, _, off in fields:
            assert spec.dtype.fields[name][1] == off
            assert f"// @{off} " in spec.wgsl() or f"// @{off}\n" in spec.wgsl() + "\n"
