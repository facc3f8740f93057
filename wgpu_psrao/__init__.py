"""wgpu-psrao: ambient occlusion from a partial scene representation, on wgpu-py."""

from .camera import Camera
from .errors import DeviceError, InputError, PsraoError
from .renderer import FrameResult, Renderer, render_scene
from .scene import Scene, load_scene
from .settings import Settings

__version__ = "0.1.0"

__all__ = [
    "Camera",
    "DeviceError",
    "FrameResult",
    "InputError",
    "PsraoError",
    "Renderer",
    "Scene",
    "Settings",
    "load_scene",
    "render_scene",
]
