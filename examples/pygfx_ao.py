"""A pygfx scene with and without psrao's ambient occlusion, side by side.

    python examples/pygfx_ao.py -o out/pygfx_ao.png          # offscreen: writes the PNG
    python examples/pygfx_ao.py --window                     # a window to orbit in (a: AO)

pygfx draws the scene as usual; wgpu_psrao.pygfx.AOEffectPass, first in the
renderer's effect passes, renders psrao's AO of the same scene graph on pygfx's
own device and multiplies it into the image. Left: pygfx alone; right: with AO.

``--export DIR`` also writes what the bridge saw and made, so that ``psrao
render`` can be compared with it (tests/test_pygfx.py does): ``scene.toml`` and
one OBJ per mesh (world-space positions, every digit kept), ``bridge_ao.npy``
(the AO texture that was multiplied in, read back), ``bridge_ao_raw.npy`` (before
the blur), ``plain.npy`` and ``with_ao.npy`` (the two RGBA images).

Needs the extra pygfx: pip install 'wgpu-psrao[pygfx]'.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

DEFAULT_OUTPUT = "out/pygfx_ao.png"
BACKGROUND = (0.06, 0.08, 0.12, 1.0)  # one flat colour: tests tell coverage by it


def build_scene(gfx):
    """A floor and a wall with objects in contact and close to each other."""
    scene = gfx.Scene()
    scene.add(gfx.Background.from_color(BACKGROUND))
    scene.add(gfx.AmbientLight(intensity=0.6))
    sun = gfx.DirectionalLight(intensity=2.2)
    sun.local.position = (2.0, 4.0, 3.0)
    scene.add(sun)

    def mesh(geometry, color, name, position=(0, 0, 0), euler=None, scale=None):
        ob = gfx.Mesh(geometry, gfx.MeshStandardMaterial(color=color, roughness=0.8))
        ob.name = name
        ob.local.position = position
        if euler is not None:
            ob.local.euler = euler
        if scale is not None:
            ob.local.scale = scale
        scene.add(ob)
        return ob

    mesh(gfx.plane_geometry(8, 8), "#d8d2c4", "floor", euler=(-np.pi / 2, 0, 0))
    mesh(gfx.plane_geometry(8, 2), "#c9d3dc", "wall", position=(0, 1.0, -1.6))
    mesh(gfx.box_geometry(1, 1, 1), "#b5523b", "box", (-1.3, 0.5, -0.6), euler=(0, 0.5, 0))
    mesh(gfx.sphere_geometry(0.55), "#4f7cac", "ball", (0.1, 0.55, -0.9))
    mesh(
        gfx.torus_knot_geometry(0.42, 0.14, 128, 16),
        "#e0b040",
        "knot",
        (1.35, 0.75, -0.5),
        euler=(0.3, 0.2, 0),
    )
    # a column of thin slabs: narrow gaps between them, and to the wall
    slab = gfx.box_geometry(0.9, 0.08, 0.5)
    stack = gfx.InstancedMesh(slab, gfx.MeshStandardMaterial(color="#7aa37a"), 4)
    stack.name = "stack"
    for i in range(4):
        m = np.eye(4)
        m[:3, 3] = (0.0, 0.04 + 0.16 * i, 0.0)
        stack.set_matrix_at(i, m)
    stack.local.position = (0.2, 0.0, 0.45)
    scene.add(stack)
    return scene


def build_camera(gfx, width: int, height: int):
    camera = gfx.PerspectiveCamera(50, width / height)
    camera.local.position = (0.4, 2.3, 4.6)
    camera.look_at((0.0, 0.45, -0.5))
    return camera


def write_psrao_scene(scene, directory: Path) -> dict[str, bytes]:
    """scene.toml and one OBJ per mesh: the bridge's psrao scene, for `psrao render`."""
    files = {}
    lines = [
        "# written by examples/pygfx_ao.py: the psrao scene the bridge built",
        "[camera]",
    ]
    cam = scene.camera
    for key in ("eye", "target", "up"):
        lines.append(f"{key} = [{', '.join(repr(float(v)) for v in getattr(cam, key))}]")
    lines.append(f"fov_y = {float(cam.fov_y)!r}")
    for i, m in enumerate(scene.meshes):
        name = f"mesh{i:02d}.obj"
        obj = [f"# {m.name}"]
        obj += [f"v {x!r} {y!r} {z!r}" for x, y, z in m.positions.tolist()]
        obj += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in m.indices.tolist()]
        files[name] = ("\n".join(obj) + "\n").encode()
        lines += ["", "[[mesh]]", f'path = "{name}"', f'name = "{m.name}"']
    files["scene.toml"] = ("\n".join(lines) + "\n").encode()
    return files


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", default=DEFAULT_OUTPUT, help="side-by-side PNG")
    p.add_argument("--width", type=int, default=480, help="width of each half [pixels]")
    p.add_argument("--height", type=int, default=360, help="height [pixels]")
    p.add_argument("--samples", type=int, default=16, help="AO directions per pixel")
    p.add_argument("--steps", type=int, default=16, help="AO march steps per direction")
    p.add_argument("--radius", type=float, default=0.6, help="AO radius [scene units]")
    p.add_argument("--export", metavar="DIR", help="also write what the bridge saw and made")
    p.add_argument("--window", action="store_true", help="orbit the scene in a window")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return run(args)
    except ModuleNotFoundError as e:
        if e.name != "pygfx":
            raise
        print("pygfx_ao.py: error: needs pygfx: pip install 'wgpu-psrao[pygfx]'", file=sys.stderr)
        return 2
    except Exception as e:  # psrao's errors: one line, no traceback
        from wgpu_psrao.errors import PsraoError

        if not isinstance(e, PsraoError):
            raise
        print(f"pygfx_ao.py: error: {e}", file=sys.stderr)
        return e.exit_code


def run(args) -> int:
    import pygfx as gfx

    from wgpu_psrao import Settings
    from wgpu_psrao.export import (
        check_output_dir,
        check_output_path,
        npy_bytes,
        png_bytes,
        write_outputs,
    )
    from wgpu_psrao.pygfx import AOEffectPass

    settings = Settings().replace(
        _source="flags",
        samples=args.samples,
        steps=args.steps,
        radius=args.radius,
        width=args.width,
        height=args.height,
    )
    if args.window:
        return run_window(gfx, settings)
    if args.output == DEFAULT_OUTPUT:
        Path(DEFAULT_OUTPUT).parent.mkdir(exist_ok=True)
    out = check_output_path(args.output, "-o", ".png")
    export = check_output_dir(args.export, "--export") if args.export else None

    os.environ.setdefault("RENDERCANVAS_FORCE_OFFSCREEN", "1")
    from rendercanvas.offscreen import RenderCanvas

    w, h = args.width, args.height
    canvas = RenderCanvas(size=(w, h), pixel_ratio=1)
    # pixel_scale 1: pygfx's colour texture is the canvas' size, and so is the AO
    renderer = gfx.WgpuRenderer(canvas, pixel_scale=1)
    scene, camera = build_scene(gfx), build_camera(gfx, w, h)
    ao_pass = AOEffectPass(scene, camera, settings)
    renderer.effect_passes = [ao_pass, *renderer.effect_passes]
    canvas.request_draw(lambda: renderer.render(scene, camera))

    images = {}
    for name, enabled in (("plain", False), ("with_ao", True)):
        ao_pass.enabled = enabled
        img = canvas.draw()
        if img is None:  # rendercanvas logs a draw function's error and returns None
            print("pygfx_ao.py: error: pygfx could not draw (see the log above)", file=sys.stderr)
            return 1
        images[name] = np.asarray(img).copy()
    gap = np.zeros((h, 4, 4), np.uint8)
    gap[..., 3] = 255
    side = np.concatenate([images["plain"], gap, images["with_ao"]], axis=1)
    png = png_bytes(side)

    bridge = ao_pass.ao
    frame = bridge.frame
    files = {}
    if export is not None:
        files = write_psrao_scene(bridge.renderer.scene, export)
        files["bridge_ao.npy"] = npy_bytes(bridge.ao())
        files["bridge_ao_raw.npy"] = npy_bytes(bridge.renderer.ao())
        files["plain.npy"] = npy_bytes(images["plain"])
        files["with_ao.npy"] = npy_bytes(images["with_ao"])
    # all or nothing: an export that cannot be written leaves the PNG as it was
    write_outputs(files={out: png}, directories={export: files} if export is not None else {})
    print(f"wrote {out} (left: pygfx, right: pygfx with psrao's AO)")
    if export is not None:
        print(f"exported {', '.join(files)} to {export}")
    r = bridge.renderer
    print(
        f"psrao AO on pygfx's device ({r.ctx.describe()}), pygfx {gfx.__version__}: "
        f"{r.triangle_count} triangles in {len(r.scene.meshes)} meshes, {w}x{h}, "
        f"{settings.samples} samples x {settings.steps} steps, radius {settings.radius:g}"
    )
    for name in frame.passes:
        print(f"  {name:<10} {frame.timings_ms[name]:9.2f} ms ({frame.timing_method})")
    return 0


def run_window(gfx, settings) -> int:
    """An interactive window: orbit with the mouse, 'a' toggles the AO."""
    has_display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if sys.platform.startswith("linux") and not has_display:
        print("pygfx_ao.py: error: --window needs a display (DISPLAY is not set)", file=sys.stderr)
        return 2
    from rendercanvas.auto import RenderCanvas, loop

    from wgpu_psrao.pygfx import AOEffectPass

    canvas = RenderCanvas(size=(settings.width, settings.height), title="pygfx + psrao AO (a)")
    renderer = gfx.WgpuRenderer(canvas)
    scene = build_scene(gfx)
    camera = build_camera(gfx, settings.width, settings.height)
    gfx.OrbitController(camera, register_events=renderer)
    ao_pass = AOEffectPass(scene, camera, settings)
    renderer.effect_passes = [ao_pass, *renderer.effect_passes]

    @renderer.add_event_handler("key_down")
    def _toggle(event):
        if event.key.lower() == "a":
            ao_pass.enabled = not ao_pass.enabled
            canvas.request_draw()

    canvas.request_draw(lambda: renderer.render(scene, camera))
    loop.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
