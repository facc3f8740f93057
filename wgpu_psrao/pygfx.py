"""psrao's ambient occlusion for pygfx: a scene graph in, an AO texture on pygfx's device out.

pygfx, the wgpu-py ecosystem's renderer, has no ambient occlusion of its own.
This bridge builds a psrao :class:`~wgpu_psrao.scene.Scene` from a pygfx scene
graph (every visible ``gfx.Mesh`` with its world transform, instances included;
a perspective camera; the size of pygfx's colour texture), renders the AO with
a psrao :class:`~wgpu_psrao.renderer.Renderer` on pygfx's own device, and hands
back the AO as a ``wgpu.GPUTexture`` on that device. :class:`AOEffectPass`
multiplies it into pygfx's image as one of the renderer's effect passes, so the
AO never passes through the host::

    import pygfx as gfx
    from wgpu_psrao import Settings
    from wgpu_psrao.pygfx import AOEffectPass

    renderer = gfx.WgpuRenderer(canvas)
    ao = AOEffectPass(scene, camera, Settings(samples=16, steps=16, radius=0.5))
    renderer.effect_passes = [ao, *renderer.effect_passes]  # before anti-aliasing
    renderer.render(scene, camera)  # AO is rendered and multiplied in at the flush

Lower level, for compositing of one's own: ``PsraoAO(settings).render(scene,
camera, (w, h))`` returns the r32float AO texture (1 = open, background 1).

What is read from pygfx: ``geometry.positions`` and ``geometry.indices``
(triangles or quads, within the index buffer's ``draw_range``), ``world.matrix``
and, for an ``InstancedMesh``, each instance's matrix; the camera's world matrix
and projection. Skinning, morph targets and a material's nonlinear transform are
not applied: the AO sees the rest pose. Zero-area triangles (pygfx's UV spheres
have them at the poles) are dropped without a warning.

Needs the extra ``pygfx`` (``pip install 'wgpu-psrao[pygfx]'``); tested with
pygfx 0.17.0.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from typing import ClassVar

import numpy as np

try:
    import pygfx as gfx
    from pygfx.renderers.wgpu import EffectPass, get_shared
    from pygfx.renderers.wgpu.engine.effectpasses import FullQuadPass
except ModuleNotFoundError as e:
    if e.name != "pygfx" and not (e.name or "").startswith("pygfx."):
        raise
    raise ModuleNotFoundError(
        "wgpu_psrao.pygfx needs pygfx: pip install 'wgpu-psrao[pygfx]'", name="pygfx"
    ) from None

from .camera import Camera
from .errors import culprit
from .renderer import FrameResult, Renderer
from .scene import Scene
from .settings import Settings

PYGFX_TESTED = "0.17.0"


# ------------------------------------------------------------------ the scene
def camera_from_pygfx(camera, size: tuple[int, int]) -> Camera:
    """psrao's pinhole camera for a pygfx ``PerspectiveCamera`` drawing ``size`` pixels.

    Eye, view direction and up come from the camera's world matrix (it looks along
    its local -z), the vertical field of view from its projection at that size's
    aspect (pygfx's ``fov`` is a reference angle that the aspect and zoom adjust).
    """
    if not isinstance(camera, gfx.Camera):
        raise culprit("camera", f"must be a pygfx camera (got {type(camera).__name__})")
    w, h = size
    camera.set_view_size(w, h)  # what pygfx's renderer does before each render
    proj = np.asarray(camera.projection_matrix, dtype=np.float64)
    if proj[3, 3] != 0.0 or proj[3, 2] == 0.0:
        raise culprit("camera", "is orthographic (fov 0): psrao needs a perspective camera")
    if proj[0, 2] != 0.0 or proj[1, 2] != 0.0:
        raise culprit("camera", "has an off-axis projection (a view offset): not supported")
    aspect_error = abs(proj[0, 0] * (w / h) / proj[1, 1] - 1.0)
    if aspect_error > 2.0 / min(w, h):
        raise culprit(
            "camera",
            f"its projection's aspect differs from the image's {w}x{h}: psrao needs square "
            "pixels (pygfx: maintain_aspect=True)",
        )
    m = np.asarray(camera.world.matrix, dtype=np.float64)
    eye = m[:3, 3]
    forward = -m[:3, 2] / np.linalg.norm(m[:3, 2])
    up = m[:3, 1] / np.linalg.norm(m[:3, 1])
    # a target far enough from the eye that target - eye keeps the direction exactly
    target = eye + forward * max(1.0, float(np.abs(eye).max()))
    fov_y = math.degrees(2.0 * math.atan(1.0 / proj[1, 1]))
    return Camera(tuple(eye), tuple(target), tuple(up), fov_y).validate("camera")


def visible_meshes(root, include: Callable | None = None) -> list:
    """The ``gfx.Mesh`` objects under ``root`` that are drawn (visible, with geometry)."""
    out = []
    for ob in root.iter(lambda o: isinstance(o, gfx.Mesh), skip_invisible=True):
        geometry = ob.geometry
        if geometry is None or getattr(geometry, "indices", None) is None:
            continue
        if include is None or include(ob):
            out.append(ob)
    return out


def _mesh_arrays(ob) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(positions, triangle indices, world matrices: one, or one per instance)."""
    positions = np.asarray(ob.geometry.positions.data)
    index_buffer = ob.geometry.indices
    raw = np.asarray(index_buffer.data)
    offset, count = index_buffer.draw_range
    drawn = raw[offset : offset + count]  # draw_range counts rows (flat: single indices)
    if raw.ndim == 2 and raw.shape[1] == 4:  # quads, as pygfx draws them
        tris = np.concatenate([drawn[:, [0, 1, 2]], drawn[:, [0, 2, 3]]])
    else:
        tris = drawn.reshape(-1, 3) if raw.ndim == 1 else drawn
    world = np.asarray(ob.world.matrix, dtype=np.float64)
    if isinstance(ob, gfx.InstancedMesh):
        data = ob.instance_buffer.data
        n = ob.instance_buffer.draw_range[1]
        instances = np.asarray(data["matrix"][:n], dtype=np.float64).transpose(0, 2, 1)
        return positions, tris, [world @ inst for inst in instances]
    return positions, tris, [world]


def scene_from_pygfx(
    root, camera, size: tuple[int, int], include: Callable | None = None, **scene_kw
) -> Scene:
    """A psrao Scene of the meshes drawn under ``root``, seen by ``camera`` at ``size``.

    ``include(ob) -> bool`` leaves meshes out (e.g. a transparent overlay). The arrays
    go through :meth:`Scene.from_arrays`, so a mesh with bad data is named by its
    index in the list (``positions[2]``), the meshes' names by their pygfx names.
    """
    meshes = visible_meshes(root, include)
    if not meshes:
        raise culprit("pygfx scene", "has no visible gfx.Mesh with an index buffer to occlude")
    positions, indices, matrices, names = [], [], [], []
    for i, ob in enumerate(meshes):
        pos, tris, mats = _mesh_arrays(ob)
        for k, mat in enumerate(mats):
            positions.append(pos)
            indices.append(tris)
            matrices.append(mat)
            base = ob.name or f"{type(ob).__name__.lower()}{i}"
            names.append(base if len(mats) == 1 else f"{base}[{k}]")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*degenerate triangle")
        return Scene.from_arrays(
            positions,
            indices,
            matrices,
            camera=camera_from_pygfx(camera, size),
            names=names,
            source="<pygfx>",
            **scene_kw,
        )


def _graph_key(root, include) -> tuple:
    """Changes when what the AO sees of the graph changes (not the camera)."""
    key = []
    for ob in visible_meshes(root, include):
        g = ob.geometry
        inst = ob.instance_buffer.rev if isinstance(ob, gfx.InstancedMesh) else None
        key.append(
            (
                id(ob),
                id(g.positions),
                g.positions.rev,
                id(g.indices),
                g.indices.rev,
                g.indices.draw_range,
                inst,
                np.asarray(ob.world.matrix).tobytes(),
            )
        )
    return tuple(key)


# ---------------------------------------------------------------- the AO
class PsraoAO:
    """psrao's AO of a pygfx scene graph, rendered on pygfx's device.

    ``settings``: psrao Settings (width and height are replaced by each render's
    size); None takes psrao's defaults with a radius of a tenth of the scene's
    bounding-box diagonal, as psrao does for a mesh file. ``device``: defaults to
    pygfx's shared device (``pygfx.renderers.wgpu.get_shared().device``).
    """

    def __init__(
        self, settings: Settings | None = None, device=None, include: Callable | None = None
    ):
        self.device = device if device is not None else get_shared().device
        self.settings = settings.validate() if settings is not None else None
        self.include = include
        self.renderer: Renderer | None = None
        self.frame: FrameResult | None = None
        self.scene_builds = 0  # times the scene graph was read again (geometry, transforms)
        self.last_ms: dict[str, float] = {}
        self._key: tuple | None = None

    def update_scene(self, root, camera, size: tuple[int, int]) -> Scene:
        """Read the graph again when a mesh, its data or its transform changed."""
        key = _graph_key(root, self.include)
        if self.renderer is None or key != self._key:
            t0 = time.perf_counter()
            scene = scene_from_pygfx(root, camera, size, self.include)
            if self.settings is None:
                self.settings = scene.render_settings()  # the framing radius
            if self.renderer is None:
                self.renderer = Renderer(scene, self.settings, device=self.device)
            else:
                self.renderer.set_scene(scene)
            self._key = key
            self.scene_builds += 1
            self.last_ms["scene"] = (time.perf_counter() - t0) * 1e3
        return self.renderer.scene

    def render(self, root, camera, size: tuple[int, int]):
        """Render the AO of ``root`` seen by ``camera`` at ``size`` = (width, height)
        pixels; returns the AO texture (r32float, on ``self.device``, blurred when
        the settings blur): see :meth:`Renderer.texture` for its usage and lifetime."""
        w, h = (int(v) for v in size)
        self.update_scene(root, camera, (w, h))
        self.renderer.set_camera(camera_from_pygfx(camera, (w, h)))
        settings = self.settings.replace(_source="pygfx bridge", width=w, height=h)
        self.frame = self.renderer.render(settings, outputs=("ao",))
        return self.texture()

    def texture(self):
        """The AO texture of the last render (the one AOEffectPass multiplies in)."""
        return self.renderer.texture(self.frame.plan.ao_final)

    def ao(self) -> np.ndarray:
        """The last AO as numpy (H, W) float32, read back from :meth:`texture`."""
        tex = self.texture()
        w, h = tex.size[0], tex.size[1]
        data = self.device.queue.read_texture(
            {"texture": tex}, {"bytes_per_row": w * 4, "rows_per_image": h}, (w, h, 1)
        )
        return np.frombuffer(data, dtype=np.float32).reshape(h, w).copy()


class AOEffectPass(EffectPass):
    """A pygfx effect pass that multiplies psrao's AO into the image.

    Put it first in ``renderer.effect_passes`` (before the anti-aliasing passes). At
    each flush it renders the AO of ``scene`` seen by ``camera`` at the size of
    pygfx's colour texture, then draws ``colour * mix(1, ao, strength)``; alpha is
    kept. ``enabled = False`` skips both. ``.ao`` is the :class:`PsraoAO`.
    """

    uniform_type: ClassVar[dict] = dict(EffectPass.uniform_type, strength="f4")

    wgsl = """
        @fragment
        fn fs_main(varyings: Varyings) -> @location(0) vec4<f32> {
            let texel = vec2i(varyings.position.xy);
            let color = textureLoad(colorTex, texel, 0);
            let ao = textureLoad(aoTex, texel, 0).x;
            return vec4<f32>(color.rgb * mix(1.0, ao, u_effect.strength), color.a);
        }
    """

    def __init__(
        self,
        scene,
        camera,
        settings: Settings | None = None,
        *,
        strength: float = 1.0,
        include: Callable | None = None,
    ):
        super().__init__()
        self.scene = scene
        self.camera = camera
        self.ao = PsraoAO(settings, device=self._device, include=include)
        self.strength = strength

    @property
    def strength(self) -> float:
        """How much of the AO is applied: 0 none, 1 all of it."""
        return float(self._uniform_data["strength"])

    @strength.setter
    def strength(self, value: float) -> None:
        v = float(value)
        if not 0.0 <= v <= 1.0:
            raise culprit("strength", f"must be in [0, 1] (got {value!r})")
        self._uniform_data["strength"] = v

    def render(self, command_encoder, color_tex, depth_tex, target_tex):
        # psrao's passes go to the queue now, before pygfx submits this encoder.
        ao = self.ao.render(self.scene, self.camera, color_tex.size[:2])
        self._uniform_data["time"] = time.perf_counter()
        FullQuadPass.render(
            self, command_encoder, colorTex=color_tex, aoTex=ao.create_view(), targetTex=target_tex
        )


__all__ = [
    "PYGFX_TESTED",
    "AOEffectPass",
    "PsraoAO",
    "camera_from_pygfx",
    "scene_from_pygfx",
    "visible_meshes",
]
