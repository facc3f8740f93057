"""The command line: ``psrao render | reference | bench | gui``.

Flags for render settings are generated from :class:`~wgpu_psrao.settings.Settings`
(one description per setting). Bad input ends with exit status 2 and one line
naming the culprit; device problems with status 3; never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
import warnings

from .errors import InputError, PsraoError
from .settings import Settings

# subcommand -> module providing add_arguments(parser) and run(args) -> int
SUBCOMMANDS = {
    "render": ("wgpu_psrao.cli", "render a scene to a PNG, optionally export buffers"),
    "reference": ("wgpu_psrao.reference_cli", "ray-traced ground truth (Embree) for a render"),
    "bench": ("wgpu_psrao.bench", "the accuracy-versus-time trade-off report"),
    "gui": ("wgpu_psrao.app.gui", "the desktop tuning inspector"),
}

# subcommand -> (the pyproject extra that installs what it needs, the modules it imports
# from that extra). Without them the command still exists and says what to install.
EXTRAS = {
    "reference": ("reference", ("embreex",)),
    "bench": ("bench", ("embreex", "matplotlib", "scipy")),
    "gui": ("gui", ("imgui_bundle", "rendercanvas")),
}


def missing_modules(command: str) -> list[str]:
    """The modules of ``command``'s extra that cannot be imported here (not importing them)."""
    import importlib.util

    missing = []
    for module in EXTRAS.get(command, ("", ()))[1]:
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(module)
    return missing


def _needs_extra(command: str, modules: list[str]):
    """The run function of a command whose extra is not installed: one line, exit 2."""
    extra = EXTRAS[command][0]

    def run(args: argparse.Namespace) -> int:
        raise InputError(
            f"psrao {command} needs the extra '{extra}' (missing: {', '.join(modules)}): "
            f"pip install 'wgpu-psrao[{extra}]'"
        )

    return run


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of printing usage and exiting."""

    def error(self, message: str):
        raise InputError(message)


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    """One flag per setting, with help from the settings description."""
    for f in Settings.fields():
        meta = f.metadata
        flag = Settings.flag_of(f.name)
        rng = ""
        if meta["choices"]:
            rng = "|".join(meta["choices"])
        elif meta["lo"] is not None:
            rng = f"{meta['lo']:g}..{meta['hi']:g}"
        units = f" {meta['units']}" if meta["units"] else ""
        default = ",".join(map(str, f.default)) if isinstance(f.default, tuple) else f.default
        text = f"{meta['help']} [{rng}{units}; default {default}]".replace("%", "%%")
        if isinstance(f.default, bool):
            parser.add_argument(
                flag, dest=f.name, action=argparse.BooleanOptionalAction, default=None, help=text
            )
        else:
            parser.add_argument(flag, dest=f.name, default=None, metavar=f.name.upper(), help=text)
    parser.add_argument(
        "--settings",
        dest="settings_file",
        metavar="FILE",
        help="settings TOML (as saved by the GUI)",
    )


def settings_from_args(args: argparse.Namespace, base: Settings) -> Settings:
    """``base`` <- --settings FILE <- explicit flags, each validated and named in errors."""
    s = base
    if getattr(args, "settings_file", None):
        s = Settings.from_toml(args.settings_file, base=s)
    changes = {}
    for f in Settings.fields():
        raw = getattr(args, f.name, None)
        if raw is None:
            continue
        changes[f.name] = _parse_flag_value(f, raw)
    return s.replace(_source="flags", **changes) if changes else s


def _parse_flag_value(f, raw):
    if isinstance(raw, bool) or isinstance(f.default, tuple | str):
        return raw
    flag = Settings.flag_of(f.name)
    try:
        if isinstance(f.default, int):
            return int(raw, 0) if raw.strip().lower().startswith("0x") else int(raw)
        return float(raw)
    except ValueError:
        kind = "an integer" if isinstance(f.default, int) else "a number"
        raise InputError(f"{flag}: must be {kind} (got {raw!r})") from None


def load_scene_arg(path: str | None):
    from .scene import load_scene

    return load_scene(path)


# ---------------------------------------------------------------------- render
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scene", nargs="?", help="scene TOML or mesh file (default: the bundled scene)"
    )
    parser.add_argument("-o", "--output", metavar="OUT.png", help="PNG of the chosen view")
    parser.add_argument(
        "--export",
        metavar="DIR",
        help="write what the frame has: ao.npy (+ ao_blurred.npy) where the scene's effects "
        "have AO, mask.npy, position.npy, normal.npy, shading_normal.npy where they have "
        "shading, meta.json (lists the files)",
    )
    parser.add_argument(
        "--frames",
        default="1",
        metavar="N",
        help="render N whole frames and report each pass's median and range over frames 2..N "
        "(the first includes shader compilation) [1..1000; default 1]",
    )
    parser.add_argument(
        "--submit",
        choices=("auto", "frame", "pass"),
        default=None,
        help="frame: every pass in one command buffer (pass times from GPU timestamps where "
        "the device's are trusted); pass: one submission per pass, each timed on the wall "
        "clock; auto: frame where timestamps are trusted, else pass [default: pass with "
        "--frames, else auto]",
    )
    add_settings_arguments(parser)


def prepare_render(args: argparse.Namespace) -> dict:
    """Validate everything a render needs, before any GPU work: raises InputError."""
    from .export import check_output_dir, check_output_path
    from .frame import make_plan

    if not args.output and not args.export:
        raise InputError("-o/--output: give an output PNG (or --export DIR)")
    out = check_output_path(args.output, "-o", ".png") if args.output else None
    export_dir = check_output_dir(args.export, "--export") if args.export else None
    frames = _int_flag(args.frames, "--frames", 1, 1000)
    scene = load_scene_arg(args.scene)
    settings = settings_from_args(args, scene.render_settings())
    if frames > 1 and settings.accumulate > 1:
        raise InputError(
            "--frames: times single frames; leave it out with --accumulate N (or give "
            "--accumulate 1)"
        )
    exports = ("ao", "surface", "shading_normal")
    outputs = (("image",) if out else ()) + (exports if export_dir else ())
    make_plan(settings, scene.effects, outputs, True)  # e.g. a view the effects cannot give
    submit = getattr(args, "submit", None) or ("pass" if frames > 1 else "auto")
    return dict(
        submit=submit,
        out=out,
        export_dir=export_dir,
        frames=frames,
        scene=scene,
        settings=settings,
        outputs=outputs,
    )


def run(args: argparse.Namespace) -> int:
    from .export import export_files, png_bytes, write_outputs
    from .renderer import Renderer

    job = prepare_render(args)
    out, export_dir, frames = job["out"], job["export_dir"], job["frames"]
    scene, settings, outputs = job["scene"], job["settings"], job["outputs"]

    t0 = time.perf_counter()
    renderer = Renderer(scene, settings)
    estimate = renderer.memory_estimate(renderer.plan(settings, outputs))
    print(
        f"GPU memory for {settings.width}x{settings.height}: textures "
        f"{sum(estimate.values()) / 2**20:.1f} MiB + scene buffers "
        f"{renderer.scene_buffer_bytes() / 2**20:.1f} MiB"
    )
    submit = job["submit"]
    frame = renderer.render(outputs=outputs, submit=submit)
    # --accumulate N: one more AO frame per render until N are in the mean
    steps = [frame]
    while frame.plan.accumulate and frame.accumulated < settings.accumulate:
        frame = renderer.render(outputs=outputs, submit=submit)
        steps.append(frame)
    history = [frame]
    for _ in range(frames - 1):
        renderer.invalidate()
        history.append(renderer.render(outputs=outputs, submit=submit))
    if frames > 1:
        frame = _median_frame(history[1:])
    files = export_files(renderer, frame, settings) if export_dir else {}
    png = png_bytes(renderer.image()) if out else None
    # Everything is computed before anything is written, and written all or nothing:
    # an export that cannot be written leaves the PNG as it was, and the other way round.
    write_outputs(
        files={out: png} if out else {}, directories={export_dir: files} if export_dir else {}
    )
    if out:
        print(f"wrote {out}")
    if export_dir:
        print(f"exported {', '.join(files)} to {export_dir}")
    _print_timings(renderer, frame, settings, time.perf_counter() - t0)
    notice = renderer.cut_short_notice()
    if notice:
        print(f"  note: {notice}")
    if len(steps) > 1:
        total = sum(f.frame_ms for f in steps)
        print(
            f"  accumulated {frame.accumulated} frames ({frame.accumulated * settings.samples} "
            f"directions per pixel) in {total:.1f} ms; the times above are the last frame's"
        )
    return 0


def _int_flag(raw: str, flag: str, lo: int, hi: int) -> int:
    try:
        value = int(raw)
    except ValueError:
        raise InputError(f"{flag}: must be an integer (got {raw!r})") from None
    if not lo <= value <= hi:
        raise InputError(f"{flag}: must be in [{lo}, {hi}] (got {value})")
    return value


def _median_frame(frames):
    """The last frame, with per-pass medians and ranges over ``frames``."""
    import statistics
    from dataclasses import replace

    last = frames[-1]
    timed = [n for n in last.passes if n in last.timings_ms]
    med = {n: statistics.median(f.timings_ms[n] for f in frames) for n in timed}
    spread = {
        n: (min(f.timings_ms[n] for f in frames), max(f.timings_ms[n] for f in frames))
        for n in timed
    }
    walls = [f.frame_ms for f in frames]
    spread["frame"] = (min(walls), max(walls))
    queues = [f.queue_ms for f in frames]
    spread["queue"] = (min(queues), max(queues))
    return replace(
        last,
        timings_ms=med,
        frame_ms=statistics.median(walls),
        queue_ms=statistics.median(queues),
        spread_ms=spread,
        frame_count=len(frames),
    )


def _print_timings(renderer, frame, settings, seconds: float) -> None:
    w, h = settings.width, settings.height
    print(
        f"{renderer.scene.source}: {renderer.triangle_count} triangles, {w}x{h}, "
        f"{settings.method}/{frame.plan.storage}, "
        f"{settings.samples} samples x {settings.effective_steps} steps, "
        f"on {renderer.ctx.describe()}"
    )
    spread = frame.spread_ms

    def rng(name: str) -> str:
        return f"  [{spread[name][0]:.2f} .. {spread[name][1]:.2f}]" if spread else ""

    for name in frame.passes:
        if name in frame.timings_ms:
            print(f"  {name:<10} {frame.timings_ms[name]:9.2f} ms{rng(name)}")
    total = sum(frame.timings_ms.values())
    what = (
        f"median of {frame.frame_count} frames after a warm-up frame, [min .. max]"
        if spread
        else "first frame, includes shader compilation"
    )
    if frame.timings_ms:
        print(f"  {'sum':<10} {total:9.2f} ms ({frame.timing_method}; {what})")
    else:
        print(f"  (one submission; this device's timestamps are not trusted: {what})")
    how = "one submission" if frame.submission == "frame" else "one submission per pass"
    print(f"  queue      {frame.queue_ms:9.2f} ms{rng('queue')} (submit + wait, {how})")
    print(f"  frame      {frame.frame_ms:9.2f} ms{rng('frame')} (render call, wall clock)")
    print(f"  total {seconds:.2f} s including start-up")


# ------------------------------------------------------------------------ main
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="psrao", description="Ambient occlusion from a partial scene representation."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_text) in SUBCOMMANDS.items():
        missing = missing_modules(name)
        if not missing:
            try:
                mod = importlib.import_module(module)
            except ModuleNotFoundError as e:
                if name not in EXTRAS or e.name is None:
                    raise
                missing = [e.name]  # imported by the command, found missing on the way
        if missing:
            # an optional part that is not installed: the command is there and says so
            extra = EXTRAS[name][0]
            text = f"{help_text} (needs: pip install 'wgpu-psrao[{extra}]')"
            p = sub.add_parser(name, help=text, description=text, add_help=False)
            # whatever follows (--help included) is the command's: it only says what to install
            done = argparse.Namespace(_run=_needs_extra(name, missing))
            p.parse_known_args = lambda args=None, namespace=None, done=done: (done, [])
            continue
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    warnings.simplefilter("default")
    formatwarning = warnings.formatwarning
    warnings.formatwarning = lambda m, c, *a, **k: f"warning: {m}\n"  # one line, no source
    try:
        parser = build_parser()
        if not argv:
            parser.print_help()
            return 2
        args = parser.parse_args(argv)
        if not getattr(args, "_run", None):
            parser.print_help()
            return 2
        return args._run(args)
    except PsraoError as e:
        print(f"psrao: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("psrao: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (psrao ... | head): not an error of ours
        # (as the Python docs advise: point stdout at devnull so the final flush is quiet)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as e:
        if os.environ.get("PSRAO_DEBUG"):
            raise
        print(
            f"psrao: internal error: {type(e).__name__}: {e} "
            "(a bug: please report it; PSRAO_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1
    finally:
        warnings.formatwarning = formatwarning


if __name__ == "__main__":
    sys.exit(main())
