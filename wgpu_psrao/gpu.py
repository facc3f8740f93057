"""The one GPU device, its features and limits, and accounting of what it holds.

``get_context()`` picks the adapter once, asks for ``primitive-index`` (the
main path of the triangle pass) and ``timestamp-query`` when offered, and the
adapter's own limits for colour attachments, storage buffers and textures.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

from .errors import DeviceError

# bytes per texel of every texture format the renderer uses
FORMAT_BYTES = {
    "depth32float": 4,
    "r32uint": 4,
    "r32float": 4,
    "rgba8unorm": 4,
    "rg32float": 8,
    "rgba16float": 8,
    "rgba32uint": 16,
    "rgba32float": 16,
}

NO_ADAPTER_HELP = (
    "no GPU adapter found: install a Vulkan driver (on Debian/Ubuntu without a GPU: "
    "sudo apt-get install mesa-vulkan-drivers, Mesa's software driver lavapipe)"
)

# shader-int64 + its atomics: the compute back pass keeps depth and triangle in one
# 64-bit atomic (one phase instead of two, passes/triangle.py); it loads the word
# back, which min-max alone does not allow
_WANTED_FEATURES = (
    "primitive-index",
    "timestamp-query",
    "shader-int64",
    "shader-int64-atomic-min-max",
    "shader-int64-atomic-all-ops",
)
_WANTED_LIMITS = (
    "max-color-attachment-bytes-per-sample",
    "max-storage-buffer-binding-size",
    "max-buffer-size",
    "max-texture-dimension-2d",
)


@dataclass
class GpuContext:
    adapter: object
    device: object
    features: frozenset[str]
    limits: dict[str, int]
    lost: list[str] = field(default_factory=list)

    @property
    def has_primitive_index(self) -> bool:
        return "primitive-index" in self.features

    @property
    def has_atomic64(self) -> bool:
        """64-bit integer atomics, atomicMax and atomicLoad (the compute back pass)."""
        wanted = {"shader-int64", "shader-int64-atomic-min-max", "shader-int64-atomic-all-ops"}
        return wanted <= self.features

    @property
    def has_timestamps(self) -> bool:
        return "timestamp-query" in self.features

    def summary(self) -> dict:
        info = self.adapter.info
        return {
            "device": info.get("device", ""),
            "description": info.get("description", ""),
            "vendor": info.get("vendor", ""),
            "adapter_type": info.get("adapter_type", ""),
            "backend_type": info.get("backend_type", ""),
            "features": sorted(f for f in self.features if f in _WANTED_FEATURES),
        }

    def describe(self) -> str:
        s = self.summary()
        return f"{s['device']} via {s['backend_type']}"


_CONTEXT: GpuContext | None = None


def get_context() -> GpuContext:
    """The process-wide device (created on first use)."""
    global _CONTEXT
    if _CONTEXT is None or _CONTEXT.lost:
        _CONTEXT = _create_context()
    return _CONTEXT


def create_context(
    without_features: tuple[str, ...] = (), limits: dict[str, int] | None = None
) -> GpuContext:
    """A new device on the default adapter; ``without_features`` leaves features off and
    ``limits`` asks for other (e.g. lower) limits: real devices for testing fallbacks."""
    return _create_context(without_features, limits)


def context_for_device(device) -> GpuContext:
    """A context around a caller's own ``wgpu.GPUDevice`` (pygfx's, an application's).

    psrao then creates every buffer, texture and pipeline on that device and submits
    to its queue. No feature is required (see requirements.py); the limits a frame
    needs are checked per frame plan by the Renderer, with a DeviceError naming
    what is missing.
    """
    import wgpu

    if not isinstance(device, wgpu.GPUDevice):
        raise DeviceError(f"device: expected a wgpu.GPUDevice (got {type(device).__name__})")
    return GpuContext(device.adapter, device, frozenset(device.features), dict(device.limits))


def _create_context(without_features: tuple[str, ...] = (), limits_override=None) -> GpuContext:
    if not os.environ.get("XDG_RUNTIME_DIR"):
        # wgpu/Mesa warn on every start without it; a private temp dir is enough.
        path = os.path.join(tempfile.gettempdir(), f"psrao-xdg-{os.getuid()}")
        os.makedirs(path, mode=0o700, exist_ok=True)
        os.environ["XDG_RUNTIME_DIR"] = path
    import wgpu

    try:
        adapter = wgpu.gpu.request_adapter_sync(power_preference="high-performance")
    except RuntimeError as e:
        raise DeviceError(NO_ADAPTER_HELP) from e
    if adapter is None:
        raise DeviceError(NO_ADAPTER_HELP)
    features = [f for f in _WANTED_FEATURES if f in adapter.features and f not in without_features]
    limits = {k: adapter.limits[k] for k in _WANTED_LIMITS if k in adapter.limits}
    limits.update(limits_override or {})
    ctx_lost: list[str] = []
    try:
        device = adapter.request_device_sync(
            label="psrao:device", required_features=features, required_limits=limits
        )
    except Exception as e:
        raise DeviceError(
            f"could not create a device on {adapter.info.get('device', '?')}: {e}"
        ) from e
    return GpuContext(adapter, device, frozenset(device.features), dict(device.limits), ctx_lost)


def mip_sizes(size: tuple[int, int], levels: int) -> list[tuple[int, int]]:
    """Sizes of a texture's mip levels, as WebGPU makes them: max(1, floor(size / 2^l))."""
    return [(max(1, size[0] >> level), max(1, size[1] >> level)) for level in range(levels)]


def texture_bytes(size: tuple[int, int], fmt: str, mips: int = 1) -> int:
    return sum(w * h for w, h in mip_sizes(size, mips)) * FORMAT_BYTES[fmt]


class ResourceTracker:
    """Creates labelled buffers and textures and keeps count of their bytes."""

    def __init__(self, device) -> None:
        self.device = device
        self.items: dict[str, tuple[object, int]] = {}
        self.created = 0  # lifetime count: a steady frame loop must not grow it
        self._generation: dict[str, int] = {}  # which creation of a name is live

    def texture(self, name: str, size: tuple[int, int], fmt: str, usage: int, mips: int = 1):
        self.release(name)
        tex = self.device.create_texture(
            label=f"psrao:{name}",
            size=(size[0], size[1], 1),
            format=fmt,
            usage=usage,
            mip_level_count=mips,
        )
        self.items[name] = (tex, texture_bytes(size, fmt, mips))
        self._created(name)
        return tex

    def buffer(self, name: str, size: int, usage: int, data: bytes | None = None):
        self.release(name)
        size = max(int(size), 16)
        if data is not None:
            buf = self.device.create_buffer_with_data(label=f"psrao:{name}", data=data, usage=usage)
        else:
            buf = self.device.create_buffer(label=f"psrao:{name}", size=size, usage=usage)
        self.items[name] = (buf, buf.size)
        self._created(name)
        return buf

    def _created(self, name: str) -> None:
        self.created += 1
        self._generation[name] = self.created

    def generation(self, name: str) -> int:
        """Changes whenever ``name`` is (re)created: part of every bind group's key."""
        return self._generation[name]

    def get(self, name: str):
        return self.items[name][0]

    def __contains__(self, name: str) -> bool:
        return name in self.items

    def release(self, name: str) -> None:
        item = self.items.pop(name, None)
        if item is not None:
            item[0].destroy()

    def release_all(self, keep: set[str] | None = None) -> None:
        for name in list(self.items):
            if keep is None or name not in keep:
                self.release(name)

    def bytes(self) -> dict[str, int]:
        return {name: nbytes for name, (_, nbytes) in self.items.items()}

    def total_bytes(self) -> int:
        return sum(nbytes for _, nbytes in self.items.values())
