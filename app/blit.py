"""Shows an rgba8unorm image in the window's view area (``wgsl/tools/blit_pass.wgsl``).

One pipeline per canvas format, created once; one bind group per source
texture, re-made only when the texture itself changes (a resize or a new view
source), so a steady frame loop creates no GPU objects.
"""

from __future__ import annotations

import numpy as np

from wgpu_psrao.shaders import compile_shader


class Blit:
    def __init__(self, device, target_format: str):
        import wgpu

        self.device = device
        self.target_format = target_format
        module = compile_shader(device, "blit_pass.wgsl")
        self._layout = device.create_bind_group_layout(
            label="psrao:blit",
            entries=[
                {
                    "binding": 0,
                    "visibility": wgpu.ShaderStage.FRAGMENT,
                    "texture": {"sample_type": "float"},
                },
                {
                    "binding": 1,
                    "visibility": wgpu.ShaderStage.FRAGMENT,
                    "buffer": {"type": "uniform"},
                },
            ],
        )
        self.pipeline = device.create_render_pipeline(
            label="psrao:blit",
            layout=device.create_pipeline_layout(
                label="psrao:blit", bind_group_layouts=[self._layout]
            ),
            vertex={"module": module, "entry_point": "vs_main"},
            fragment={
                "module": module,
                "entry_point": "fs_main",
                "targets": [{"format": target_format}],
                "constants": {"srgb_target": target_format.endswith("-srgb")},
            },
            primitive={"topology": "triangle-list"},
        )
        self._rect = device.create_buffer(
            label="psrao:blit-rect",
            size=16,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        )
        self._rect_bytes = b""
        self._source = None
        self._bind_group = None
        self.bind_groups_created = 0

    def encode(self, encoder, target_view, source, rect, clear=(0.1, 0.1, 0.11, 1.0)) -> None:
        """Clear ``target_view`` and draw ``source`` into ``rect`` = (x, y, w, h) pixels."""
        x, y, w, h = (int(v) for v in rect)
        data = np.array([x, y, max(w, 1), max(h, 1)], dtype=np.float32).tobytes()
        if data != self._rect_bytes:
            self.device.queue.write_buffer(self._rect, 0, data)
            self._rect_bytes = data
        if source is not self._source:
            self._bind_group = self.device.create_bind_group(
                label="psrao:blit",
                layout=self._layout,
                entries=[
                    {"binding": 0, "resource": source.create_view()},
                    {"binding": 1, "resource": {"buffer": self._rect, "offset": 0, "size": 16}},
                ],
            )
            self._source = source
            self.bind_groups_created += 1
        rp = encoder.begin_render_pass(
            label="psrao:blit",
            color_attachments=[
                {"view": target_view, "clear_value": clear, "load_op": "clear", "store_op": "store"}
            ],
        )
        if source is not None and w > 0 and h > 0:
            rp.set_viewport(x, y, w, h, 0.0, 1.0)
            rp.set_pipeline(self.pipeline)
            rp.set_bind_group(0, self._bind_group)
            rp.draw(3)
        rp.end()


def pick_format(context, adapter) -> str:
    """The canvas format: the preferred one, without ``-srgb`` where that is offered
    (the renderer writes display values); the blit decodes when only sRGB is offered."""
    preferred = context.get_preferred_format(adapter)
    plain = preferred.removesuffix("-srgb")
    caps = getattr(context, "_capabilities", None)
    formats = caps.get("formats", ()) if isinstance(caps, dict) else ()
    if preferred.endswith("-srgb") and (not formats or plain in formats):
        return plain
    return preferred


def read_texture_rgba(device, texture) -> np.ndarray:
    """(H, W, 4) uint8 RGBA of an rgba8/bgra8 texture with COPY_SRC."""
    w, h = texture.size[0], texture.size[1]
    data = device.queue.read_texture(
        {"texture": texture}, {"bytes_per_row": w * 4, "rows_per_image": h}, (w, h, 1)
    )
    arr = np.frombuffer(data, dtype=np.uint8).reshape(h, w, 4).copy()
    if texture.format.startswith("bgra"):
        arr = arr[..., [2, 1, 0, 3]]
    arr[..., 3] = 255
    return arr
