"""``psrao gui [SCENE]``: the desktop tuning inspector (Dear ImGui via imgui-bundle).

One draw function serves the window, an offscreen canvas and the tests
(style.md, 7): render what changed (the renderer re-runs only passes whose
inputs changed), blit the chosen view into the view area, draw the panel with
``wgpu.utils.imgui.ImguiRenderer`` on the same device, and read the window
back when a screenshot is asked for. Errors during a session (a bad file, a
device error) are shown in the panel; the GUI keeps running.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np

from wgpu_psrao.errors import DeviceError, InputError, PsraoError
from wgpu_psrao.frame import VIEW_NEEDS, slice_conflicts, view_has_data
from wgpu_psrao.settings import Settings

from .file_browser import FileBrowser
from .specs import GUI_SPECS
from .views import ERROR_VIEW, ErrorHeatmap, reference_key

WINDOW_SIZE = (1040, 680)
HISTORY = 120
# the cap of the running AO mean a GUI session starts with when the settings leave
# accumulation off (1): a still view converges, a change starts again (docs/gui.md)
GUI_ACCUMULATE = 16
SCRIPT_TIMEOUT_S = 300.0  # a scripted run waiting on the reference gives up after this


class Stats:
    """Rolling per-pass times of re-renders and GUI frame times."""

    def __init__(self) -> None:
        self.history: dict[str, deque] = {}
        self.last_passes: dict[str, float] = {}
        self.frame_ms: deque = deque(maxlen=HISTORY)
        self.renders = 0

    def add_render(self, frame) -> None:
        if not frame.passes:
            return
        self.renders += 1
        self.last_passes = {name: frame.timings_ms[name] for name in frame.passes}
        for name in [*frame.timings_ms, "sum"]:
            self.history.setdefault(name, deque([0.0] * (self.renders - 1), maxlen=HISTORY))
        for name, values in self.history.items():
            if name == "sum":
                values.append(sum(frame.timings_ms.values()))
            else:
                values.append(frame.timings_ms.get(name, 0.0))


class GuiApp:
    """The inspector on a rendercanvas canvas (GLFW window or offscreen)."""

    def __init__(self, canvas, scene, settings: Settings, resolution_scale: float = 0.5):
        import wgpu
        from imgui_bundle import implot
        from wgpu.utils.imgui import ImguiRenderer

        from wgpu_psrao.gpu import get_context
        from wgpu_psrao.renderer import Renderer

        from .blit import Blit, pick_format
        from .camera_control import CameraControl
        from .panel import Inspector

        self.canvas = canvas
        self.ctx = get_context()
        self.device = self.ctx.device
        self.resolution_scale = float(resolution_scale)
        self.view = settings.view
        self.settings = settings
        self.messages: list[str] = []
        self.notice = ""
        self.frame = None
        self.frame_index = 0
        self.stats = Stats()
        # the hierarchical march's cap cut many directions short (Renderer.cut_short_notice)
        self.march_note: str | None = None
        self.heatmap = ErrorHeatmap()
        self.heatmap_dirty = False
        self.reference_rays = 64
        self._heatmap_tex = None
        self._shown_ao_version = None
        self._capture: tuple[str, bool] | None = None
        self.last_capture: np.ndarray | None = None
        self._dialog = None
        self.browser = FileBrowser()
        self._dirty = True
        self.reference_pending = False

        # The canvas shares the renderer's device; COPY_SRC for screenshots with the panel.
        self.canvas_context = canvas.get_wgpu_context()
        self.format = pick_format(self.canvas_context, self.ctx.adapter)
        self.canvas_context.configure(
            device=self.device,
            format=self.format,
            usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC,
        )
        self.renderer = Renderer(scene, self.render_settings(), context=self.ctx)
        self.control = CameraControl(scene.camera)
        self._scene_bounds(scene)
        self.blit = Blit(self.device, self.format)
        self.gui = ImguiRenderer(self.device, canvas)
        implot.create_context()
        self.inspector = Inspector(self)
        self.gui.set_gui(self.inspector.draw)
        canvas.add_event_handler(
            self._on_event, "pointer_down", "pointer_up", "pointer_move", "wheel", "key_down"
        )
        canvas.add_event_handler(self._on_resize, "resize")

    # ------------------------------------------------------------ geometry
    def _scene_bounds(self, scene) -> None:
        lo, hi = scene.bounds()
        self.scene_size = float(np.linalg.norm(hi - lo)) or 1.0

    def logical_size(self) -> tuple[float, float]:
        return self.canvas.get_logical_size()

    def view_rect(self) -> tuple[float, float, float, float]:
        """The render area in logical pixels: right of the panel."""
        from .panel import PANEL_WIDTH

        w, h = self.logical_size()
        return (PANEL_WIDTH, 0.0, max(w - PANEL_WIDTH, 1.0), max(h, 1.0))

    def render_size(self) -> tuple[int, int]:
        _, _, w, h = self.view_rect()
        ratio = self.canvas.get_pixel_ratio()
        s = self.resolution_scale
        return max(1, round(w * ratio * s)), max(1, round(h * ratio * s))

    def render_settings(self) -> Settings:
        """The settings the renderer gets: the panel's, at the view area's size, with
        the error view drawn over the renderer's AO view."""
        w, h = self.render_size()
        view = "ao" if self.view == ERROR_VIEW else self.view
        if "ao" not in self.renderer_effects() and view == "ao":
            view = "final"
        return self.settings.replace(_source="gui", width=w, height=h, view=view)

    def renderer_effects(self) -> tuple[str, ...]:
        r = getattr(self, "renderer", None)
        return r.scene.effects if r is not None else ("ao",)

    def outputs(self) -> tuple[str, ...]:
        """The image, and the AO kept alive in every view (when the scene has it): the
        renderer holds only what a frame needs, so without it a switch back from a
        debug view would re-run the AO instead of only the composite."""
        return ("image", "ao") if "ao" in self.renderer_effects() else ("image",)

    def reference_key(self) -> tuple:
        return reference_key(self.renderer, self.render_settings())

    def quantization_step(self, bits) -> tuple[np.ndarray, int]:
        """The coarsest packing box's quantization step per axis at ``bits``, and how
        many boxes the packing frame has (renderer.packing_boxes)."""
        from wgpu_psrao.packing import quantization_step

        boxes = self.renderer.packing_boxes(self.settings.replace(storage="packed"))
        steps = [quantization_step(ext, bits) for *_, ext in boxes]
        return max(steps, key=lambda s: float(np.linalg.norm(s))), len(boxes)

    def scene_name(self) -> str:
        src = self.renderer.scene.source
        return Path(src).name if src not in ("<api>", "") else src

    # ------------------------------------------------------------- actions
    def error(self, msg: str) -> None:
        self.messages.append(msg)
        del self.messages[:-5]

    def apply(self, changes: dict) -> None:
        """Validate panel changes with the settings description (as the CLI does)."""
        try:
            s = self.settings.replace(_source="gui", **changes)
            s = self._slice_limits(s, changes)
            if not view_has_data(s):
                # the view has nothing to show for these settings: back to the picture
                s = s.replace(_source="gui", view="final")
                self.view = "final"
            self.settings = s
            self._dirty = True
        except InputError as e:
            self.error(str(e))

    def _slice_limits(self, s, changes: dict):
        """The slice estimator runs with the linear march, falloff none, at most two
        layers and no --adaptive (frame.slice_conflicts): choosing it switches those,
        choosing one of them the other way switches it back to rays; a notice says so."""
        if s.method != "psrao" or s.estimator != "slices":
            return s
        fix = slice_conflicts(s)
        if not fix:
            return s
        if "estimator" not in changes:
            fix = {"estimator": "rays"}
        said = ", ".join(f"{k} {v}" for k, v in fix.items())
        self.notice = f"estimator slices: switched to {said}"
        return s.replace(_source="gui", **fix)

    def set_view(self, view: str) -> None:
        if view == "ao" and "ao" not in self.renderer_effects():
            self.error("view 'ao' needs the effect \"ao\" in the scene's effects")
            return
        needs = VIEW_NEEDS.get(view)
        if needs and not view_has_data(self.settings.replace(_source="gui", view=view)):
            # the view shows what only some settings make: switch to them, and say so
            fix = {k: v[0] for k, v in needs.items() if getattr(self.settings, k) not in v}
            self.settings = self.settings.replace(_source="gui", **fix)
            said = ", ".join(f"{k} {v}" for k, v in fix.items())
            self.notice = f"view '{view}': switched to {said}"  # information, not an error
        self.view = view
        if view != ERROR_VIEW:
            self.settings = self.settings.replace(_source="gui", view=view)
        self._dirty = True

    def set_resolution_scale(self, scale: float) -> None:
        rs = GUI_SPECS["resolution_scale"]
        self.resolution_scale = float(min(max(scale, rs["lo"]), rs["hi"]))
        self._dirty = True

    def request_reference(self) -> None:
        try:
            self._render()  # the surface of exactly this frame
            self.heatmap.request(self.renderer, self.render_settings(), self.reference_rays)
            if self.view != ERROR_VIEW:
                self.set_view(ERROR_VIEW)
        except PsraoError as e:
            self.error(str(e))
        except ImportError as e:
            self.error(f"the reference needs embreex (pip install embreex): {e}")

    def open_path(self, path: str) -> None:
        from wgpu_psrao.scene import load_scene

        if not path.strip():
            self.error("open: give a path to a scene (.toml) or a mesh file")
            return
        try:
            scene = load_scene(path.strip())
            settings = scene.render_settings(base=self.settings)
            self.heatmap.cancel()
            self.renderer.set_scene(scene)
        except PsraoError as e:
            self.error(str(e))
            return
        except Exception as e:  # a mesh loader's own error: keep running
            self.error(f"{path}: cannot open ({type(e).__name__}: {e})")
            return
        self.settings = settings
        self.control.reset(scene.camera)
        self._scene_bounds(scene)
        self.heatmap = ErrorHeatmap()
        self.notice = f"opened {path.strip()}"
        self._dirty = True

    def open_dialog(self) -> None:
        helpers = ("zenity", "kdialog", "matedialog", "qarma", "yad")
        if sys.platform.startswith("linux") and not any(shutil.which(h) for h in helpers):
            # no native dialog here: the ImGui browser (app/file_browser.py)
            src = Path(self.renderer.scene.source)
            self.browser.open(src.parent if src.exists() else None)
            return
        from imgui_bundle import portable_file_dialogs as pfd

        self._dialog = pfd.open_file(
            "Open a scene or mesh",
            "",
            ["Scenes and meshes", "*.toml *.obj *.ply *.stl *.off *.glb *.gltf", "All", "*"],
        )

    def _poll_dialog(self) -> None:
        if self._dialog is not None and self._dialog.ready():
            files = self._dialog.result()
            self._dialog = None
            if files:
                self.open_path(files[0])

    def on_drop(self, paths) -> None:
        if paths:
            self.open_path(str(paths[0]))

    def request_screenshot(self, path: str, with_panel: bool = True) -> None:
        from wgpu_psrao.export import check_output_path

        try:
            check_output_path(path, "screenshot", ".png")
        except InputError as e:
            self.error(str(e))
            return
        self._capture = (path, with_panel)

    def current_view_image(self) -> np.ndarray:
        """The current view at render resolution (RGBA uint8), without the panel."""
        if self.view == ERROR_VIEW and self.heatmap.image is not None:
            return self.heatmap.image
        return self.renderer.image().copy()

    def export_buffers(self, out_dir: str) -> None:
        from wgpu_psrao.export import check_output_dir, export_files, write_directory

        try:
            d = check_output_dir(out_dir, "export")
            s = self.render_settings()
            frame = self.renderer.render(
                settings=s,
                camera=self.control.camera,
                outputs=("image", "ao", "surface", "shading_normal"),
            )
            self.stats.add_render(frame)
            files = export_files(self.renderer, frame, s)
            write_directory(d, files)
            self.notice = f"exported {len(files)} files to {d}"
        except PsraoError as e:
            self.error(str(e))

    def save_settings(self, path: str) -> None:
        from wgpu_psrao.export import atomic_write_bytes, check_output_path

        try:
            p = check_output_path(path, "settings", ".toml")
            atomic_write_bytes(p, self.render_settings_for_file().to_toml().encode())
            self.notice = f"saved {p}"
        except PsraoError as e:
            self.error(str(e))

    def render_settings_for_file(self) -> Settings:
        s = self.render_settings()
        return s.replace(_source="gui", view=self.settings.view)

    def load_settings(self, path: str) -> None:
        try:
            s = Settings.from_toml(path, base=self.settings)
        except PsraoError as e:
            self.error(str(e))
            return
        self.settings = s
        if self.view != ERROR_VIEW:
            self.view = s.view
        self.notice = f"loaded {path} (width and height follow the window)"
        self._dirty = True

    # -------------------------------------------------------------- events
    def _on_event(self, event: dict) -> None:
        if self.control.handle_event(event, self.view_rect()):
            self._dirty = True
            self.canvas.request_draw()

    def _on_resize(self, event: dict) -> None:
        self._dirty = True

    # ---------------------------------------------------------------- draw
    def accumulating(self) -> bool:
        """Whether the running AO mean has fewer frames than the cap: draw on."""
        f = self.frame
        return f is not None and f.plan.accumulate and f.accumulated < self.settings.accumulate

    def _render(self) -> None:
        """Re-render if anything changed, or add one more frame to the running AO mean
        while camera and settings stay; the renderer runs only the passes it must."""
        s = self.render_settings()
        cam = self.control.camera
        if (
            not self._dirty
            and self.frame is not None
            and s == self.renderer.settings
            and cam == self.renderer.camera
            and not self.accumulating()
        ):
            return
        self._dirty = False
        frame = self.renderer.render(settings=s, camera=cam, outputs=self.outputs())
        self.frame = frame
        self.stats.add_render(frame)
        if "ao" in frame.passes:
            self.march_note = self.renderer.cut_short_notice()
        if "ao" in frame.passes or "blur_y" in frame.passes:
            self.heatmap_dirty = True

    def _update_heatmap(self) -> None:
        import wgpu

        hm = self.heatmap
        if hm.poll():
            self.heatmap_dirty = True
        if not (self.heatmap_dirty and hm.reference is not None and self.view == ERROR_VIEW):
            return
        plan = self.frame.plan if self.frame else None
        if plan is None or not plan.ao:
            return
        self.heatmap_dirty = False
        hm.update(self.renderer.ao(blurred=plan.blur))
        if hm.image is None:
            return
        h, w = hm.image.shape[:2]
        if self._heatmap_tex is None or self._heatmap_tex.size[:2] != (w, h):
            self._heatmap_tex = self.device.create_texture(
                label="psrao:gui-heatmap",
                size=(w, h, 1),
                format="rgba8unorm",
                usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST,
            )
        self.device.queue.write_texture(
            {"texture": self._heatmap_tex},
            np.ascontiguousarray(hm.image).tobytes(),
            {"bytes_per_row": w * 4, "rows_per_image": h},
            (w, h, 1),
        )

    def _source_texture(self):
        if self.view == ERROR_VIEW and self._heatmap_tex is not None:
            return self._heatmap_tex
        return self.renderer.res.get("color") if "color" in self.renderer.res else None

    def draw(self) -> None:
        """The one draw function: window, offscreen canvas and tests."""
        t0 = time.perf_counter()
        self.frame_index += 1
        self._poll_dialog()
        try:
            self._render()
            if self.reference_pending:
                self.reference_pending = False
                self.request_reference()
            self._update_heatmap()
        except PsraoError as e:
            self.error(str(e))
            self._dirty = False
        tex = self.canvas_context.get_current_texture()
        ratio = self.canvas.get_pixel_ratio()
        x, y, w, h = (v * ratio for v in self.view_rect())
        enc = self.device.create_command_encoder(label="psrao:gui-blit")
        self.blit.encode(enc, tex.create_view(), self._source_texture(), (x, y, w, h))
        self.device.queue.submit([enc.finish()])
        self.gui.render()
        if self._capture is not None:
            path, with_panel = self._capture
            self._capture = None
            self._save_capture(tex, path, with_panel)
        self.stats.frame_ms.append((time.perf_counter() - t0) * 1e3)

    def _save_capture(self, tex, path: str, with_panel: bool) -> None:
        from wgpu_psrao.export import atomic_write_bytes, png_bytes

        from .blit import read_texture_rgba

        try:
            img = read_texture_rgba(self.device, tex) if with_panel else self.current_view_image()
            self.last_capture = img
            atomic_write_bytes(path, png_bytes(img))
            self.notice = f"saved {path}"
        except PsraoError as e:
            self.error(str(e))

    def close(self) -> None:
        self.heatmap.cancel()


# ------------------------------------------------------------------- the CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    from wgpu_psrao.cli import add_settings_arguments

    parser.add_argument(
        "scene", nargs="?", help="scene TOML or mesh file (default: the bundled scene)"
    )
    parser.add_argument(
        "--frames", type=int, metavar="N", help="scripted run: render N frames, then exit"
    )
    parser.add_argument(
        "--screenshot",
        metavar="OUT.png",
        help="scripted run: PNG of the window including the panel after the last frame "
        "(with --frames; 3 frames when --frames is not given)",
    )
    rs = GUI_SPECS["resolution_scale"]
    parser.add_argument(
        "--resolution-scale",
        dest="resolution_scale",
        type=float,
        default=rs["default"],
        metavar="S",
        help=f"{rs['help']} [{rs['lo']:g}..{rs['hi']:g}; default {rs['default']:g}]",
    )
    parser.add_argument(
        "--window-size",
        dest="window_size",
        default=f"{WINDOW_SIZE[0]}x{WINDOW_SIZE[1]}",
        metavar="WxH",
        help=f"window size in logical pixels [default {WINDOW_SIZE[0]}x{WINDOW_SIZE[1]}]",
    )
    parser.add_argument(
        "--error-view",
        action="store_true",
        help="start in the error heatmap view and compute the Embree reference at once "
        "(a scripted run waits for it before its screenshot)",
    )
    add_settings_arguments(parser)


def _parse_window_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--window-size: must be WxH such as 1040x680 (got {text!r})") from None
    if not (480 <= w <= 16384 and 200 <= h <= 16384):
        raise InputError(f"--window-size: must be at least 480x200 (got {text!r})")
    return w, h


def run(args: argparse.Namespace) -> int:
    from wgpu_psrao.cli import settings_from_args
    from wgpu_psrao.export import check_output_path
    from wgpu_psrao.scene import load_scene

    frames = args.frames
    if frames is not None and frames < 1:
        raise InputError(f"--frames: must be >= 1 (got {frames})")
    if args.screenshot:
        check_output_path(args.screenshot, "--screenshot", ".png")
        frames = frames or 3
    rs = GUI_SPECS["resolution_scale"]
    if not rs["lo"] <= args.resolution_scale <= rs["hi"]:
        raise InputError(
            f"--resolution-scale: must be in [{rs['lo']:g}, {rs['hi']:g}] "
            f"(got {args.resolution_scale})"
        )
    size = _parse_window_size(args.window_size)
    scene = load_scene(args.scene)
    settings = settings_from_args(args, scene.render_settings())
    if settings.accumulate == 1 and args.accumulate is None:
        settings = settings.replace(accumulate=GUI_ACCUMULATE)
    try:
        import imgui_bundle  # noqa: F401
        import rendercanvas  # noqa: F401
    except ImportError as e:
        raise InputError(
            f"psrao gui needs imgui-bundle and rendercanvas (pip install 'wgpu-psrao[gui]'): {e}"
        ) from None

    offscreen = os.environ.get("RENDERCANVAS_FORCE_OFFSCREEN", "").lower() in ("1", "true")
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if not has_display and sys.platform.startswith("linux") and not offscreen:
        if frames is None:
            raise InputError(
                "psrao gui: no display (DISPLAY is not set); run it on a desktop or "
                "under Xvfb, or script it with --frames N --screenshot OUT.png"
            )
        offscreen = True  # a scripted run works without a window
    if offscreen and frames is None:
        raise InputError("psrao gui: offscreen (RENDERCANVAS_FORCE_OFFSCREEN) needs --frames N")
    return (
        _run_offscreen(scene, settings, args, frames, size)
        if offscreen
        else _run_window(scene, settings, args, frames, size)
    )


def _make_app(canvas, scene, settings, args) -> GuiApp:
    app = GuiApp(canvas, scene, settings, resolution_scale=args.resolution_scale)
    if not view_has_data(settings):  # e.g. --view iterations with the linear march
        app.set_view(settings.view)  # switches to the settings the view shows, and says so
    if args.error_view:
        app.set_view(ERROR_VIEW)
        app.reference_pending = True  # on the first frame, once the window has its size
    return app


class _Script:
    """Counts frames of a scripted run; waits for a pending reference before the last."""

    def __init__(self, app: GuiApp, frames: int | None, screenshot: str | None):
        self.app, self.frames, self.screenshot = app, frames, screenshot
        self.t0 = time.perf_counter()
        self.done = False
        self.failure: str | None = None

    def step(self) -> None:
        app = self.app
        if self.frames is None:
            app.draw()
            return
        waiting = (
            app.heatmap.running() or app.reference_pending
        ) and time.perf_counter() - self.t0 < SCRIPT_TIMEOUT_S
        last = app.frame_index + 1 >= self.frames and not waiting
        if last and self.screenshot:
            app._capture = (self.screenshot, True)
        if waiting:
            time.sleep(0.05)
        app.draw()
        if last:
            if app.messages:
                self.failure = app.messages[-1]
            elif self.screenshot and app.last_capture is None:
                self.failure = "the screenshot was not saved"
            self.done = True


def _finish(script: _Script) -> int:
    script.app.close()
    if script.failure:
        raise DeviceError(f"psrao gui: {script.failure}")
    if script.screenshot:
        print(f"wrote {script.screenshot}")
    return 0


def _run_offscreen(scene, settings, args, frames, size) -> int:
    from rendercanvas.offscreen import RenderCanvas

    canvas = RenderCanvas(size=size)
    app = _make_app(canvas, scene, settings, args)
    script = _Script(app, frames, args.screenshot)
    canvas.request_draw(script.step)
    while not script.done:
        canvas._events.flush()
        canvas.draw()
    return _finish(script)


def _run_window(scene, settings, args, frames, size) -> int:
    import glfw
    from rendercanvas.glfw import RenderCanvas, loop

    canvas = RenderCanvas(
        size=size, title="psrao gui - $fps fps", update_mode="continuous", max_fps=30, vsync=False
    )
    app = _make_app(canvas, scene, settings, args)
    script = _Script(app, frames, args.screenshot)

    def draw() -> None:
        try:
            script.step()
        except Exception as e:  # rendercanvas would only log it: end a scripted run
            if frames is None:
                app.error(f"{type(e).__name__}: {e}")
                return
            script.failure, script.done = f"{type(e).__name__}: {e}", True
        if script.done:
            canvas.close()

    def on_drop(_window, paths) -> None:
        app.on_drop(paths)

    app._drop_callback = on_drop  # keep a reference for glfw
    glfw.set_drop_callback(canvas._window, on_drop)
    canvas.request_draw(draw)
    loop.run()
    if frames is None:
        app.close()
        return 0
    if not script.done:
        script.failure = script.failure or "the window closed before the last frame"
    return _finish(script)
