"""The tuning GUI: an offscreen canvas driven by real input events, and a real
window under Xvfb (started here when installed; skipped with the reason when not)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("imgui_bundle", reason="the GUI needs imgui-bundle (pip install '.[gui]')")
pytest.importorskip("rendercanvas", reason="the GUI needs rendercanvas (pip install '.[gui]')")

from wgpu_psrao.app.specs import balance_bits, tooltip

from wgpu_psrao.settings import Settings

pytestmark = pytest.mark.gpu

WINDOW = (760, 720)
SCALE = 0.25  # a 400 x 720 view area renders at 100 x 180
FAST = {"samples": 6, "steps": 8}


# ------------------------------------------------------------------ helpers
def _pointer(kind, x, y, button=1, buttons=(), modifiers=()):
    return {
        "event_type": kind,
        "x": float(x),
        "y": float(y),
        "button": button,
        "buttons": buttons,
        "modifiers": modifiers,
        "ntouches": 0,
        "touches": {},
    }


def _wheel(x, y, dy):
    return {
        "event_type": "wheel",
        "x": float(x),
        "y": float(y),
        "dx": 0.0,
        "dy": dy,
        "modifiers": (),
    }


class Driver:
    """An offscreen canvas with the GUI on it, fed events like a window would."""

    def __init__(self):
        from rendercanvas.offscreen import RenderCanvas
        from wgpu_psrao.app.gui import GuiApp

        from wgpu_psrao.scene import load_scene

        self.canvas = RenderCanvas(size=WINDOW)
        scene = load_scene()
        self.base = scene.render_settings().replace(**FAST)
        self.app = GuiApp(self.canvas, scene, self.base, resolution_scale=SCALE)
        self.canvas.request_draw(self.app.draw)

    def draw(self) -> np.ndarray:
        self.canvas._events.flush()  # offscreen draws do not flush events themselves
        img = self.canvas.draw()
        assert img is not None, "draw error (rendercanvas logged it)"
        return np.asarray(img).copy()

    def send(self, *events) -> np.ndarray:
        """One frame per event: imgui takes one button change per frame."""
        img = None
        for ev in events:
            self.canvas.submit_event(ev)
            img = self.draw()
        return img

    def click(self, x, y) -> np.ndarray:
        self.send(
            _pointer("pointer_move", x, y),
            _pointer("pointer_down", x, y, buttons=(1,)),
            _pointer("pointer_up", x, y),
        )
        return self.draw()

    def drag(self, x0, y0, x1, y1, steps=3, button=1) -> np.ndarray:
        evs = [
            _pointer("pointer_move", x0, y0),
            _pointer("pointer_down", x0, y0, button, (button,)),
        ]
        for i in range(1, steps + 1):
            t = i / steps
            evs.append(
                _pointer("pointer_move", x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, 0, (button,))
            )
        evs.append(_pointer("pointer_up", x1, y1, button))
        self.send(*evs)
        return self.draw()

    def scroll_panel(self, dy: float) -> None:
        self.send(_pointer("pointer_move", 100, 300), _wheel(100, 300, dy))
        self.draw()

    def rect(self, name):
        """A widget's screen rectangle; scrolls the panel until it is visible."""
        for _ in range(20):
            x0, y0, x1, y1 = self.app.inspector.rects[name]
            if y0 >= 0 and y1 <= WINDOW[1]:
                return x0, y0, x1, y1
            self.scroll_panel(300.0 if y1 > WINDOW[1] else -300.0)
        raise AssertionError(f"widget {name} not visible")

    def view_pixels(self, img) -> np.ndarray:
        x0 = int(self.app.view_rect()[0]) + 2
        return img[40:, x0:, :3].astype(np.int32)  # below the view's label

    def reset(self):
        app = self.app
        app.settings = self.base
        app.set_view("final")
        app.control.reset()
        self.scroll_panel(-5000.0)
        self.draw()
        self.draw()


@pytest.fixture(scope="module")
def gui():
    d = Driver()
    d.draw()
    d.draw()
    yield d
    d.app.close()


# -------------------------------------------------------------- pure parts
def test_tooltips_come_from_the_settings_description():
    for f in Settings.fields():
        text = tooltip(f.name)
        meta = f.metadata
        assert meta["help"] in text
        assert "default:" in text and Settings.flag_of(f.name) in text
        if meta["choices"]:
            assert all(c in text for c in meta["choices"])
        elif meta["lo"] is not None:
            assert "range:" in text
    assert "range: 0.125 .. 1" in tooltip("resolution_scale")


def test_bits_sliders_keep_the_sum_at_most_32():
    assert balance_bits((11, 11, 10), 0) == (11, 11, 10)
    assert balance_bits((20, 11, 10), 0) == (20, 6, 6)
    assert sum(balance_bits((30, 11, 10), 0)) == 32
    assert balance_bits((30, 11, 10), 0) == (30, 1, 1)
    for axis in range(3):
        for v in range(1, 31):
            b = [11, 11, 10]
            b[axis] = v
            out = balance_bits(tuple(b), axis)
            assert sum(out) <= 32 and min(out) >= 1


# ------------------------------------------------------------ offscreen GUI
def test_panel_and_render_are_drawn(gui):
    img = gui.draw()
    assert img.shape[:2] == (WINDOW[1], WINDOW[0])
    panel = img[:, :300, :3].astype(int)
    view = gui.view_pixels(img)
    assert (panel.max(axis=2) < 60).mean() > 0.4, "the panel's dark background is missing"
    assert view.mean() > 80 and view.std() > 5, "the render is missing from the view area"
    assert gui.app.render_size() == (100, 180)


def test_click_checkbox_turns_blur_off_and_changes_the_image(gui):
    gui.reset()
    before = gui.draw()
    creations = gui.app.renderer.pipeline_creations
    x0, y0, _, y1 = gui.rect("blur")
    after = gui.click(x0 + 8, (y0 + y1) / 2)
    assert gui.app.settings.blur is False
    # blur off: the AO is unchanged, only the composite reads the unblurred AO now
    assert gui.app.frame.passes == ["composite"]
    assert np.abs(gui.view_pixels(after) - gui.view_pixels(before)).max() > 10
    assert gui.app.renderer.pipeline_creations - creations <= 1  # composite's new key only
    gui.click(x0 + 8, (y0 + y1) / 2)
    assert gui.app.settings.blur is True


def test_drag_radius_slider_reruns_ao_only_and_compiles_nothing(gui):
    from wgpu_psrao.app.panel import ITEM_WIDTH

    gui.reset()
    before = gui.draw()
    creations = gui.app.renderer.pipeline_creations
    r0 = gui.app.settings.radius
    x0, y0, _, y1 = gui.rect("radius")
    y = (y0 + y1) / 2
    after = gui.drag(x0 + 0.55 * ITEM_WIDTH, y, x0 + 0.9 * ITEM_WIDTH, y)
    assert gui.app.settings.radius > r0 * 1.5
    assert gui.app.frame.passes == ["ao", "blur_x", "blur_y", "composite"]
    assert gui.app.renderer.pipeline_creations == creations
    assert np.abs(gui.view_pixels(after) - gui.view_pixels(before)).mean() > 1


def test_thickness_slider_is_live_for_vbao_only(gui):
    from wgpu_psrao.app.panel import ITEM_WIDTH

    gui.reset()
    t0 = gui.app.settings.thickness
    x0, y0, _, y1 = gui.rect("thickness")
    y = (y0 + y1) / 2
    gui.drag(x0 + 0.3 * ITEM_WIDTH, y, x0 + 0.9 * ITEM_WIDTH, y)
    assert gui.app.settings.thickness == t0  # greyed out: psrao does not read it
    gui.app.apply({"method": "vbao"})
    before = gui.draw()
    x0, y0, _, y1 = gui.rect("thickness")
    y = (y0 + y1) / 2
    after = gui.drag(x0 + 0.3 * ITEM_WIDTH, y, x0 + 0.05 * ITEM_WIDTH, y)
    assert gui.app.settings.thickness < t0 * 0.5
    assert gui.app.frame.passes == ["ao", "blur_x", "blur_y", "composite"]
    # thinner: light passes behind the occluders, the picture brightens
    assert (gui.view_pixels(after) - gui.view_pixels(before)).mean() > 0.5
    gui.reset()


def test_a_cap_that_cuts_many_directions_is_noted(gui):
    gui.reset()
    gui.app.apply({"march": "hierarchical", "steps": 1})
    gui.draw()
    assert "cap (1, --steps) cut" in gui.app.march_note
    gui.app.apply({"steps": 0})  # auto: the default cap cuts (almost) none
    gui.draw()
    assert gui.app.march_note is None
    gui.reset()


def test_view_change_reruns_only_the_composite(gui):
    gui.reset()
    before = gui.draw()
    x0, y0, _, y1 = gui.rect("view_normal")
    after = gui.click(x0 + 8, (y0 + y1) / 2)
    assert gui.app.view == "normal" and gui.app.settings.view == "normal"
    assert gui.app.frame.passes == ["composite"]
    assert np.abs(gui.view_pixels(after) - gui.view_pixels(before)).mean() > 10
    creations = gui.app.renderer.pipeline_creations
    x0, y0, _, y1 = gui.rect("view_final")
    gui.click(x0 + 8, (y0 + y1) / 2)
    assert gui.app.frame.passes == ["composite"]
    assert gui.app.renderer.pipeline_creations == creations  # cached per view


def test_camera_orbit_pan_zoom_rerun_everything(gui):
    gui.reset()
    all_passes = ["triangle", "surface", "ao", "blur_x", "blur_y", "composite"]
    cam0 = gui.app.control.camera
    vx, vy, vw, vh = gui.app.view_rect()
    cx, cy = vx + vw / 2, vy + vh / 2
    before = gui.draw()
    after = gui.drag(cx, cy, cx + 60, cy + 10)
    assert gui.app.control.camera != cam0
    assert gui.app.frame.passes == all_passes
    assert np.abs(gui.view_pixels(after) - gui.view_pixels(before)).mean() > 2
    eye = np.array(gui.app.control.camera.eye)
    gui.drag(cx, cy, cx + 30, cy, button=2)  # right drag pans
    cam = gui.app.control.camera
    assert not np.allclose(cam.target, cam0.target)
    d0 = np.linalg.norm(np.array(cam.eye) - cam.target)
    gui.send(_wheel(cx, cy, 200.0))
    gui.draw()
    cam = gui.app.control.camera
    assert np.linalg.norm(np.array(cam.eye) - cam.target) > d0 * 1.2
    gui.send({"event_type": "key_down", "key": "ArrowLeft", "modifiers": ()})
    assert not np.allclose(gui.app.control.camera.eye, eye)
    # a pointer on the panel does not move the camera
    cam = gui.app.control.camera
    gui.drag(50, 300, 120, 330)
    assert gui.app.control.camera == cam


def test_resize_and_resolution_scale(gui):
    gui.reset()
    gui.app.set_resolution_scale(0.125)
    gui.draw()
    assert gui.app.frame.plan.size == (50, 90)
    gui.canvas.set_logical_size(800, 720)
    gui.draw()
    assert gui.app.frame.plan.size == (55, 90)
    gui.canvas.set_logical_size(*WINDOW)
    gui.app.set_resolution_scale(SCALE)
    gui.draw()
    assert gui.app.frame.plan.size == (100, 180)


def test_errors_are_shown_and_the_gui_keeps_running(gui, tmp_path):
    gui.reset()
    gui.app.messages.clear()
    bad = tmp_path / "broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    gui.app.open_path(str(bad))
    gui.app.open_path(str(tmp_path / "missing.ply"))
    gui.app.apply({"radius": -1.0})
    assert len(gui.app.messages) == 3
    assert "missing.ply" in gui.app.messages[1] and "radius" in gui.app.messages[2]
    gui.draw()
    assert gui.app.renderer.scene.source.endswith("default.toml")
    gui.app.messages.clear()


def test_drop_a_mesh_opens_it(gui, tmp_path):
    import trimesh

    path = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    gui.app.on_drop([str(path)])
    img = gui.draw()
    img = gui.draw()
    assert gui.app.renderer.triangle_count == 80
    assert gui.app.frame.passes[0] == "triangle"
    assert gui.view_pixels(img).std() > 5
    gui.app.open_path(gui.app.renderer.scene.source.replace("ball.obj", "ball.obj"))
    from wgpu_psrao.scene import default_scene_path

    gui.app.open_path(str(default_scene_path()))
    gui.base = gui.app.settings = gui.app.renderer.scene.render_settings().replace(**FAST)
    assert not gui.app.messages


def test_open_from_the_built_in_file_browser(gui, tmp_path, monkeypatch):
    import trimesh
    from wgpu_psrao.app.file_browser import list_entries

    sub = tmp_path / "meshes"
    sub.mkdir()
    trimesh.creation.icosphere(subdivisions=1).export(sub / "ball.obj")
    (sub / "notes.txt").write_text("not a mesh")
    (tmp_path / ".hidden.obj").write_text("")
    assert list_entries(tmp_path) == ([sub], [])
    assert list_entries(sub) == ([], [sub / "ball.obj"])

    monkeypatch.setenv("PATH", str(tmp_path))  # no zenity/kdialog: the ImGui browser
    gui.reset()
    x0, y0, x1, y1 = gui.rect("open_dialog")
    gui.click((x0 + x1) / 2, (y0 + y1) / 2)
    assert gui.app.browser.is_open
    gui.app.browser.open(tmp_path)  # start where the test's files are
    gui.draw()
    x0, y0, x1, y1 = gui.app.browser.rects["meshes/"]
    gui.click((x0 + x1) / 2, (y0 + y1) / 2)  # into the folder
    gui.draw()
    assert "notes.txt" not in gui.app.browser.rects
    x0, y0, x1, y1 = gui.app.browser.rects["ball.obj"]
    gui.click((x0 + x1) / 2, (y0 + y1) / 2)  # open the mesh
    gui.draw()
    assert not gui.app.browser.is_open
    assert gui.app.renderer.triangle_count == 80 and not gui.app.messages
    from wgpu_psrao.scene import default_scene_path

    gui.app.open_path(str(default_scene_path()))
    gui.base = gui.app.settings = gui.app.renderer.scene.render_settings().replace(**FAST)


def test_screenshots_export_and_settings_roundtrip(gui, tmp_path):
    import imageio.v3 as iio

    from wgpu_psrao.cli import main

    gui.reset()
    x0, y0, _, y1 = gui.rect("screenshot")
    gui.app.inspector.paths["screenshot"] = str(tmp_path / "window.png")
    gui.click(x0 + 5, (y0 + y1) / 2)  # the button
    win = iio.imread(tmp_path / "window.png")
    assert win.shape[:2] == (WINDOW[1], WINDOW[0])
    gui.app.request_screenshot(str(tmp_path / "view.png"), with_panel=False)
    gui.draw()
    view = iio.imread(tmp_path / "view.png")
    assert view.shape[:2] == (180, 100)

    gui.app.export_buffers(str(tmp_path / "buffers"))
    names = sorted(p.name for p in (tmp_path / "buffers").iterdir())
    assert {"ao.npy", "mask.npy", "position.npy", "normal.npy", "meta.json"} <= set(names)

    gui.app.apply({"radius": 0.3, "falloff": "linear", "bits": (12, 12, 8)})
    gui.app.save_settings(str(tmp_path / "s.toml"))
    assert not gui.app.messages
    loaded = Settings.from_toml(tmp_path / "s.toml")
    assert loaded.radius == 0.3 and loaded.bits == (12, 12, 8) and loaded.width == 100
    out = tmp_path / "cli.png"
    assert main(["render", "--settings", str(tmp_path / "s.toml"), "-o", str(out)]) == 0
    assert iio.imread(out).shape[:2] == (180, 100)
    gui.app.apply({"radius": 0.9})
    gui.app.load_settings(str(tmp_path / "s.toml"))
    assert gui.app.settings.radius == 0.3


def test_error_heatmap_in_the_background_goes_stale_on_camera_move(gui):
    pytest.importorskip("embreex", reason="the error heatmap needs embreex (Embree 4)")
    gui.reset()
    gui.app.reference_rays = 16
    x0, y0, _, y1 = gui.rect("compute_reference")
    gui.click(x0 + 5, (y0 + y1) / 2)
    assert gui.app.view == "error"
    t0 = time.perf_counter()
    while gui.app.heatmap.running():
        assert time.perf_counter() - t0 < 60, "reference did not finish"
        gui.draw()
        time.sleep(0.05)
    img = gui.draw()
    hm = gui.app.heatmap
    assert hm.image is not None and hm.image.shape[:2] == (180, 100)
    assert 0.0 <= hm.stats["mean_abs"] < 0.3
    assert not hm.stale(gui.app.reference_key())
    assert gui.app._source_texture() is gui.app._heatmap_tex
    assert gui.view_pixels(img).std() > 3
    gui.send({"event_type": "key_down", "key": "ArrowRight", "modifiers": ()})
    gui.draw()
    assert hm.stale(gui.app.reference_key())
    gui.app.set_view("final")


# ---------------------------------------------------------------- real window
def _free_display() -> int:
    for n in range(90, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    raise RuntimeError("no free X display number")


@pytest.fixture(scope="module")
def xvfb():
    if not shutil.which("Xvfb"):
        pytest.skip("Xvfb is not installed (apt-get install xvfb); CI installs it")
    n = _free_display()
    proc = subprocess.Popen(
        ["Xvfb", f":{n}", "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    sock = Path(f"/tmp/.X11-unix/X{n}")
    t0 = time.perf_counter()
    while not sock.exists():
        if proc.poll() is not None or time.perf_counter() - t0 > 15:
            proc.kill()
            pytest.skip(f"Xvfb :{n} did not start")
        time.sleep(0.05)
    yield f":{n}"
    proc.terminate()
    proc.wait(timeout=10)


def test_window_under_xvfb_saves_a_screenshot_with_the_panel(xvfb, tmp_path):
    import imageio.v3 as iio

    out = tmp_path / "shot.png"
    env = {k: v for k, v in os.environ.items() if k != "RENDERCANVAS_FORCE_OFFSCREEN"}
    env["DISPLAY"] = xvfb
    cmd = [sys.executable, "-m", "wgpu_psrao", "gui", "--frames", "3", "--screenshot", str(out)]
    cmd += ["--window-size", "760x420", "--resolution-scale", "0.25", "--samples", "6"]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    img = iio.imread(out)[..., :3].astype(int)
    assert img.shape[:2] == (420, 760)
    assert img.std() > 20, "blank screenshot"
    panel, view = img[:, :340], img[40:, 380:]
    assert (panel.max(axis=2) < 60).mean() > 0.4, "no panel background in the panel region"
    # imgui's widget blue (checkbox mark, slider grabs, headers) is in the panel
    blue = (panel[..., 2] > panel[..., 0] + 60) & (panel[..., 2] > 150)
    assert blue.sum() > 50, "no panel widgets"
    assert view.mean() > 80 and view.std() > 5, "no render in the view area"


def test_still_view_accumulates_to_the_cap_and_any_change_starts_again(gui):
    gui.reset()
    app = gui.app
    app.apply({"accumulate": 3})
    counts, renders = [], []
    for _ in range(5):
        gui.draw()
        counts.append(app.frame.accumulated)
        renders.append(app.stats.renders)
    assert counts == [1, 2, 3, 3, 3]  # one more frame per draw, then it holds
    assert renders[2] == renders[4]  # converged: no more renders
    assert "converged: 3 / 3 frames (18 directions)" == app.inspector.accumulation_text()
    mean = app.renderer.ao()
    # an AO picture (a pixel deep in the contact crease, A ~ 0.1, may see all 18 occluded)
    assert 0.0 <= mean.min() and mean.max() <= 1.0 and mean.std() > 0.05
    # raising the cap continues the mean; a camera move starts it again
    app.apply({"accumulate": 4})
    gui.draw()
    assert app.frame.accumulated == 4 and app.frame.passes[:2] == ["ao", "accumulate"]
    gui.send({"event_type": "key_down", "key": "ArrowLeft", "modifiers": ()})
    assert app.frame.accumulated == 1 and app.frame.passes[0] == "triangle"
    # a setting the AO depends on starts it again too
    gui.draw()
    assert app.frame.accumulated == 2
    app.apply({"radius": app.settings.radius * 0.8})
    gui.draw()
    assert app.frame.accumulated == 1
    gui.reset()


def test_iterations_view_switches_to_the_hierarchical_march_and_shows_a_heatmap(gui):
    gui.reset()
    assert "march" in gui.app.inspector.rects  # the march combo, from its description
    before = gui.draw()
    x0, y0, _, y1 = gui.rect("view_iterations")
    after = gui.click(x0 + 8, (y0 + y1) / 2)
    s = gui.app.settings
    assert (s.view, s.method, s.march) == ("iterations", "psrao", "hierarchical")
    assert "switched to" in gui.app.notice and not gui.app.messages
    assert "hiz" in gui.app.frame.passes and "ao" in gui.app.frame.passes
    view = gui.view_pixels(after)
    # a colour map, not the grey picture: channels differ where the scene is
    assert np.abs(view[..., 0] - view[..., 2]).mean() > 20
    assert np.abs(view - gui.view_pixels(before)).mean() > 10
    # back to the linear march: the heatmap has nothing to show, the picture returns
    gui.app.apply({"march": "linear"})
    gui.draw()
    assert gui.app.settings.view == "final" and gui.app.view == "final"


# (view, the layers a click switches to, its pass, layers it keeps, layers it leaves)
LAYER_VIEWS = [("back_depth", 2, "back", 3, 1), ("peel_depth", 3, "peel", 3, 2)]


@pytest.mark.parametrize("view, layers, pass_name, keeps, leaves", LAYER_VIEWS)
def test_layer_views_switch_to_the_layers_they_show(gui, view, layers, pass_name, keeps, leaves):
    gui.reset()
    assert "layers" in gui.app.inspector.rects
    x0, y0, _, y1 = gui.rect(f"view_{view}")
    after = gui.click(x0 + 8, (y0 + y1) / 2)
    s = gui.app.settings
    assert (s.view, s.method, s.layers) == (view, "psrao", layers)
    assert pass_name in gui.app.frame.passes
    assert gui.view_pixels(after).std() > 5
    # three layers hold the back layer too: the view stays; too few: the picture
    gui.app.apply({"layers": keeps})
    gui.draw()
    assert gui.app.settings.view == view
    gui.app.apply({"layers": leaves})
    gui.draw()
    assert gui.app.settings.view == "final"


def test_a_view_asked_for_on_the_command_line_switches_to_its_settings(tmp_path):
    # `psrao gui --view iterations` with the default (linear) march: the GUI switches the
    # march, as choosing the view in the panel does, instead of failing on the first frame
    import subprocess
    import sys

    shot = tmp_path / "it.png"
    cmd = [sys.executable, "-m", "wgpu_psrao", "gui", "--view", "iterations"]
    cmd += ["--frames", "2", "--screenshot", str(shot), "--window-size", "480x320"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    assert shot.exists()


def test_choosing_the_slice_estimator_switches_what_it_cannot_run_with(gui):
    gui.reset()
    gui.app.apply({"march": "hierarchical", "layers": 3})
    gui.app.apply({"estimator": "slices"})
    s = gui.app.settings
    assert (s.estimator, s.march, s.layers) == ("slices", "linear", 2)
    assert "march linear" in gui.app.notice and "layers 2" in gui.app.notice
    gui.app.messages.clear()
    gui.draw()
    assert "estimator" in gui.app.inspector.rects  # the combo, from its description
    assert not gui.app.messages  # the frame ran: nothing left it cannot run with
    # choosing the hierarchical march again switches the estimator back to rays
    gui.app.apply({"march": "hierarchical"})
    assert (gui.app.settings.estimator, gui.app.settings.march) == ("rays", "hierarchical")
    assert "estimator rays" in gui.app.notice
    gui.reset()
