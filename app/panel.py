"""The inspector panel: every widget built from the settings description.

Each render setting gets a widget chosen by its description (choices -> combo,
bool -> checkbox, numbers -> slider with ctrl+click to type any valid value)
and a tooltip with its meaning, range and default (:func:`specs.tooltip`).
Changes are collected and applied by the app through ``Settings.replace``,
the same validation as the CLI; a rejected value is shown in the panel.
The screen rectangle of each widget is recorded in ``rects`` (tests click them).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from imgui_bundle import imgui, implot

from wgpu_psrao.settings import Settings

from .specs import LABELS, balance_bits, tooltip
from .views import ALL_VIEWS, ERROR_VIEW, VIEW_HELP, VIEW_LABELS

if TYPE_CHECKING:
    from .gui import GuiApp

PANEL_WIDTH = 360  # logical pixels
ITEM_WIDTH = 170  # widget frames (the label follows)
RED = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
AMBER = imgui.ImVec4(1.0, 0.8, 0.3, 1.0)
GREEN = imgui.ImVec4(0.5, 0.9, 0.5, 1.0)

# slider ranges shown (ctrl+click types any value the description allows)
UI_RANGE = {
    "samples": (1, 64),
    "steps": (0, 256),
    "guard_band": (-1, 64),
    "blur_radius": (1, 16),
    "blur_depth_sigma": (1e-3, 1.0),
    "blur_normal_power": (0.0, 64.0),
    "ambient": (0.0, 1.0),
    "accumulate": (1, 256),
}
LOG_SLIDERS = {"radius", "thickness", "blur_depth_sigma"}
SCENE_SCALED = {"radius", "thickness"}  # slider range from the scene's size
STORAGE_TEXTURES = ("tri_packed", "tri_v0", "tri_v1", "tri_v2", "tri_id")

# the blur's settings, shown while the blur is on
BLUR_SETTINGS = ("blur_radius", "blur_fit", "blur_depth_sigma", "blur_normal_power")


def _mib(n: float) -> str:
    return f"{n / 2**20:.2f} MiB"


class Inspector:
    def __init__(self, app: GuiApp):
        self.app = app
        self.rects: dict[str, tuple[float, float, float, float]] = {}
        self.paths = {
            "open": "",
            "screenshot": "psrao_screenshot.png",
            "export": "psrao_export",
            "settings": "psrao_settings.toml",
        }
        self.with_panel = True

    # -------------------------------------------------------------- helpers
    def _record(self, name: str) -> None:
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.rects[name] = (lo.x, lo.y, hi.x, hi.y)

    def _tip(self, name: str) -> None:
        self._record(name)
        imgui.set_item_tooltip(tooltip(name))

    def _setting(self, name: str, changes: dict) -> None:
        """One widget for render setting ``name`` from its description."""
        s = self.app.settings
        meta = Settings.spec(name)
        value = getattr(s, name)
        label = LABELS.get(name, name.replace("_", " "))
        if meta["choices"]:
            items = list(meta["choices"])
            changed, idx = imgui.combo(label, items.index(value), items)
            new = items[idx]
        elif isinstance(meta["default"], bool):
            changed, new = imgui.checkbox(label, value)
        elif isinstance(meta["default"], int):
            if name == "seed":
                changed, new = imgui.input_int(label, value)
                new = min(max(new, 0), int(meta["hi"]))
            else:
                lo, hi = UI_RANGE.get(name, (int(meta["lo"]), int(meta["hi"])))
                changed, new = imgui.slider_int(label, value, lo, hi)
        else:
            lo, hi = UI_RANGE.get(name, (meta["lo"], meta["hi"]))
            flags = 0
            fmt = "%.3f"
            if name in SCENE_SCALED:
                size = self.app.scene_size
                lo, hi = size * 1e-3, size * 2.0
                fmt = "%.4g"
            if name in LOG_SLIDERS:
                flags = imgui.SliderFlags_.logarithmic.value
                fmt = "%.4g"
            changed, new = imgui.slider_float(label, value, lo, hi, fmt, flags)
        self._tip(name)
        if changed and new != value:
            changes[name] = new

    def _bits(self, changes: dict) -> None:
        s = self.app.settings
        packed = s.storage == "packed"
        imgui.begin_disabled(not packed)
        bits = list(changes.get("bits", s.bits))
        imgui.text("bits per axis (sum <= 32)")
        self._tip("bits")
        for axis, name in enumerate("xyz"):
            imgui.push_id(f"bits{axis}")
            imgui.set_next_item_width(90)
            changed, v = imgui.slider_int(f"{name}##bits", bits[axis], 1, 30)
            self._tip("bits")
            self.rects[f"bits_{name}"] = self.rects["bits"]
            if axis < 2:
                imgui.same_line()
            imgui.pop_id()
            if changed and v != bits[axis]:
                bits[axis] = v
                bits = list(balance_bits(tuple(bits), axis))
        if tuple(bits) != s.bits:
            changes["bits"] = tuple(bits)
        step, boxes = self.app.quantization_step(tuple(bits))
        imgui.text(f"sum {sum(bits)}; step {step[0]:.2g}, {step[1]:.2g}, {step[2]:.2g} world u")
        imgui.set_item_tooltip(
            "quantization step per axis: extent of the packing box / (2^k - 1); with a "
            f"box per mesh ({boxes} boxes) the coarsest box's. |step| = "
            f"{np.linalg.norm(step):.3g} is also the secondary-ray offset (with a box per "
            "mesh, each pixel's own box's)"
        )
        self._setting("packing_frame", changes)
        imgui.end_disabled()

    # ----------------------------------------------------------------- draw
    def draw(self) -> None:
        app = self.app
        imgui.set_next_window_pos(imgui.ImVec2(0, 0))
        imgui.set_next_window_size(imgui.ImVec2(PANEL_WIDTH, app.logical_size()[1]))
        flags = (
            imgui.WindowFlags_.no_move.value
            | imgui.WindowFlags_.no_resize.value
            | imgui.WindowFlags_.no_collapse.value
        )
        imgui.begin("psrao inspector", None, flags)
        imgui.push_item_width(ITEM_WIDTH)
        changes: dict = {}
        try:
            self._draw_messages()
            self._draw_scene()
            if imgui.collapsing_header(
                "Ambient occlusion", imgui.TreeNodeFlags_.default_open.value
            ):
                for name in (
                    "method",
                    "storage",
                    "store_pass",
                    "march",
                    "estimator",
                    "adaptive",
                    "layers",
                    "back_pass",
                    "back_resolution",
                    "guard_band",
                    "ao_resolution",
                ):
                    self._setting(name, changes)
                self._bits(changes)
                for name in ("samples", "steps", "radius", "thickness", "falloff", "blur"):
                    # thickness: only vbao reads it
                    imgui.begin_disabled(name == "thickness" and app.settings.method != "vbao")
                    self._setting(name, changes)
                    imgui.end_disabled()
                if app.settings.blur:
                    for name in BLUR_SETTINGS:
                        self._setting(name, changes)
                for name in ("seed", "noise", "directions", "accumulate"):
                    self._setting(name, changes)
                imgui.text(self.accumulation_text())
                self._record("accumulation")
                self._setting("ambient", changes)
                changed, scale = imgui.slider_float(
                    LABELS["resolution_scale"], app.resolution_scale, 0.125, 1.0, "%.3f"
                )
                self._tip("resolution_scale")
                if changed:
                    app.set_resolution_scale(scale)
                w, h = app.render_size()
                imgui.text(f"render {w} x {h} px (follows the window)")
            self._draw_views()
            self._draw_stats()
            self._draw_export()
        finally:
            imgui.pop_item_width()
            imgui.end()
        if changes:
            app.apply(changes)
        chosen = app.browser.draw()
        if chosen is not None:
            app.open_path(str(chosen))
        self._draw_overlay()

    def accumulation_text(self) -> str:
        """'frames k / cap (k * S directions)' of the running AO mean."""
        app = self.app
        f = app.frame
        cap = app.settings.accumulate
        if f is None or not f.plan.ao:
            return "accumulated: no AO in this scene"
        k = f.accumulated
        state = "converged" if k >= cap else "accumulating"
        return f"{state}: {k} / {cap} frames ({k * app.settings.samples} directions)"

    def _draw_messages(self) -> None:
        app = self.app
        for msg in app.messages[-3:]:
            imgui.push_text_wrap_pos(PANEL_WIDTH - 16)
            imgui.text_colored(RED, msg)
            imgui.pop_text_wrap_pos()
        if app.messages and imgui.small_button("dismiss"):
            app.messages.clear()
        if app.notice:
            imgui.text_colored(GREEN, app.notice)

    def _draw_scene(self) -> None:
        app = self.app
        r = app.renderer
        imgui.text(f"scene: {app.scene_name()}")
        imgui.text(f"{r.triangle_count} triangles on {r.ctx.describe()[:34]}")
        imgui.set_next_item_width(200)
        _, self.paths["open"] = imgui.input_text("##open", self.paths["open"])
        imgui.set_item_tooltip("path of a scene (.toml) or mesh (.obj .ply .stl .off .glb .gltf)")
        imgui.same_line()
        if imgui.button("Load"):
            app.open_path(self.paths["open"])
        imgui.same_line()
        if imgui.button("Open..."):
            app.open_dialog()
        self._record("open_dialog")
        imgui.set_item_tooltip(
            "file dialog (the desktop's, via zenity or kdialog, else a built-in one); "
            "or drop a file on the window"
        )

    def _draw_views(self) -> None:
        app = self.app
        if not imgui.collapsing_header("View", imgui.TreeNodeFlags_.default_open.value):
            return
        for i, view in enumerate(ALL_VIEWS):
            if imgui.radio_button(VIEW_LABELS[view], app.view == view):
                app.set_view(view)
            self._record(f"view_{view}")
            imgui.set_item_tooltip(
                VIEW_HELP[view]
                + ("" if view == ERROR_VIEW else f"\n(setting 'view' = {view}; flag --view {view})")
            )
            if i % 2 == 0 and i + 1 < len(ALL_VIEWS):
                imgui.same_line(180)
        hm = app.heatmap
        imgui.separator()
        imgui.set_next_item_width(120)
        changed, rays = imgui.slider_int("reference rays", app.reference_rays, 2, 1024)
        imgui.set_item_tooltip(tooltip("reference_rays"))
        if changed:
            app.reference_rays = rays
        imgui.same_line()
        if imgui.button("Compute reference"):
            app.request_reference()
        self._record("compute_reference")
        imgui.set_item_tooltip("trace the Embree reference of this frame (CPU, background)")
        job = hm.job
        if job is not None and job.running:
            imgui.progress_bar(job.fraction, imgui.ImVec2(-1, 0), f"{100 * job.fraction:.0f} %")
            if imgui.small_button("cancel"):
                hm.cancel()
        elif job is not None and job.error:
            imgui.text_colored(RED, job.error)
        if hm.reference_key is not None:
            if hm.stale(app.reference_key()):
                imgui.text_colored(AMBER, "heatmap STALE: camera, size, radius or falloff changed")
            st = hm.stats
            if st:
                imgui.text(
                    f"mean |err| {st['mean_abs']:.4f}  rmse {st['rmse']:.4f}\n"
                    f"max |err| {st['max_abs']:.3f}  bias {st['bias']:+.4f}"
                )
        imgui.set_next_item_width(120)
        changed, scale = imgui.slider_float("heatmap scale", hm.scale, 0.01, 1.0, "%.3f")
        imgui.set_item_tooltip(tooltip("heatmap_scale"))
        if changed:
            hm.scale = scale
            app.heatmap_dirty = True

    def _draw_stats(self) -> None:
        app = self.app
        if not imgui.collapsing_header(
            "Timing and memory", imgui.TreeNodeFlags_.default_open.value
        ):
            return
        frame = app.frame
        st = app.stats
        method = frame.timing_method if frame else "-"
        imgui.text(f"passes of the last re-render ({method}):")
        for name, ms in st.last_passes.items():
            imgui.text(f"  {name:<10} {ms:8.2f} ms")
        imgui.text(f"  sum        {sum(st.last_passes.values()):8.2f} ms")
        if app.march_note:
            imgui.text_wrapped(f"note: {app.march_note}")
        imgui.text(
            f"GUI frame {st.frame_ms[-1] if st.frame_ms else 0:.1f} ms "
            f"(mean {np.mean(st.frame_ms) if st.frame_ms else 0:.1f}), "
            f"pipelines {app.renderer.pipeline_creations}"
        )
        if st.history and implot.begin_plot("pass times (ms) per re-render", imgui.ImVec2(-1, 150)):
            implot.setup_axes(
                "re-render",
                "ms",
                implot.AxisFlags_.auto_fit.value,
                implot.AxisFlags_.auto_fit.value,
            )
            for name, values in st.history.items():
                implot.plot_line(name, np.asarray(values, dtype=np.float64))
            implot.end_plot()
        if st.frame_ms and implot.begin_plot("GUI frame time (ms)", imgui.ImVec2(-1, 110)):
            implot.setup_axes(
                "frame", "ms", implot.AxisFlags_.auto_fit.value, implot.AxisFlags_.auto_fit.value
            )
            implot.plot_line("frame", np.asarray(st.frame_ms, dtype=np.float64))
            implot.end_plot()
        plan = app.renderer.plan(app.render_settings(), app.outputs())
        est = app.renderer.memory_estimate(plan)
        store = sum(v for k, v in est.items() if k in STORAGE_TEXTURES)
        w, h = plan.size
        imgui.text(f"triangle storage ({plan.storage}): {_mib(store)}")
        imgui.text(f"  = {store / max(w * h, 1):.0f} bytes/pixel at {w} x {h}")
        imgui.set_item_tooltip(
            "per-pixel triangle storage textures: "
            + ", ".join(k for k in est if k in STORAGE_TEXTURES)
        )
        imgui.text(f"all frame textures: {_mib(sum(est.values()))}")
        held = app.renderer.res.bytes()
        imgui.text(f"mesh buffers: {_mib(held.get('positions', 0) + held.get('indices', 0))}")

    def _draw_export(self) -> None:
        app = self.app
        if not imgui.collapsing_header("Export", imgui.TreeNodeFlags_.default_open.value):
            return
        for key, label, tip in (
            ("screenshot", "PNG", "screenshot file (.png)"),
            (
                "export",
                "dir",
                "buffers directory: ao.npy, mask.npy, position.npy, normal.npy, "
                "shading_normal.npy, meta.json (what the scene's effects give)",
            ),
            ("settings", "TOML", "settings file; psrao render --settings FILE accepts it"),
        ):
            imgui.set_next_item_width(230)
            _, self.paths[key] = imgui.input_text(f"{label}##{key}", self.paths[key])
            imgui.set_item_tooltip(tip)
        if imgui.button("Screenshot"):
            app.request_screenshot(self.paths["screenshot"], with_panel=self.with_panel)
        self._record("screenshot")
        imgui.same_line()
        _, self.with_panel = imgui.checkbox("with panel", self.with_panel)
        imgui.set_item_tooltip("on: the whole window; off: the current view at render resolution")
        if imgui.button("Export buffers"):
            app.export_buffers(self.paths["export"])
        imgui.set_item_tooltip("the same files as psrao render --export DIR")
        imgui.same_line()
        if imgui.button("Save settings"):
            app.save_settings(self.paths["settings"])
        imgui.same_line()
        if imgui.button("Load settings"):
            app.load_settings(self.paths["settings"])

    def _draw_overlay(self) -> None:
        """Labels over the view area: the view's name, busy and stale markers."""
        app = self.app
        x, y, _w, _h = app.view_rect()
        dl = imgui.get_foreground_draw_list()
        text = VIEW_LABELS[app.view]
        color = imgui.get_color_u32(imgui.ImVec4(1, 1, 1, 1))
        if app.view == ERROR_VIEW:
            hm = app.heatmap
            if hm.image is None:
                text += ": press 'Compute reference'" if not hm.running() else ": tracing..."
            elif hm.stale(app.reference_key()):
                text += "  [STALE]"
                color = imgui.get_color_u32(AMBER)
        f = app.frame
        if f is not None and f.plan.accumulate:
            text += f"  {f.accumulated}/{app.settings.accumulate}"
        dl.add_rect_filled(
            imgui.ImVec2(x + 4, y + 4),
            imgui.ImVec2(x + 12 + 7.2 * len(text), y + 24),
            imgui.get_color_u32(imgui.ImVec4(0, 0, 0, 0.55)),
        )
        dl.add_text(imgui.ImVec2(x + 8, y + 6), color, text)
