"""What the benchmark scripts share: the bench scenes they are asked for, each with a
renderer and the Embree reference at its points (the bench's `reference`), and the
passes' times of one setting's values measured in turn."""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Callable, Iterator

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.bench.runner import errors, reference, timed_frames
from wgpu_psrao.bench.scenes import BUNNY, BUNNY_SKIPPED
from wgpu_psrao.errors import PsraoError, culprit


def parse_size(text: str, flag: str) -> tuple[int, int]:
    """``WxH`` -> (W, H), both positive; else one line naming ``flag``."""
    w, sep, h = text.partition("x")
    if not (sep and w.isdigit() and h.isdigit() and int(w) > 0 and int(h) > 0):
        raise culprit(flag, f"'{text}' is not WIDTHxHEIGHT")
    return int(w), int(h)


def positive_int(text: str, flag: str) -> int:
    """A whole number of at least 1; else one line naming ``flag`` (argparse's own
    type errors print the usage too)."""
    if not text.isdigit() or int(text) < 1:
        raise culprit(flag, f"'{text}' is not a positive whole number")
    return int(text)


def parse_list(text: str, flag: str, kind: Callable[[str], object] = int) -> list:
    """``a,b,c`` -> [kind(a), kind(b), kind(c)], at least one; else one line naming ``flag``."""
    try:
        out = [kind(part) for part in text.split(",")]
    except ValueError:
        out = []
    if not out:
        name = getattr(kind, "__name__", "value")
        raise culprit(flag, f"'{text}' is not a comma-separated list of {name}s")
    return out


def exits_on_error(script: str, body: Callable[[], object]) -> int:
    """Runs ``body``; a PsraoError (a bad flag or setting) is one line on stderr and the
    error's exit status (2), never a traceback."""
    try:
        body()
    except PsraoError as e:
        print(f"{script}: error: {e}", file=sys.stderr)
        return e.exit_code
    return 0


def scene_names(raw: str) -> list[str]:
    """The comma-separated scene names, without the bunny where its mesh is missing
    (said on stderr: a table without the scene asked for is not an answer)."""
    names = raw.split(",")
    if "bunny" in names and not BUNNY.exists():
        print(BUNNY_SKIPPED, file=sys.stderr)
        names = [s for s in names if s != "bunny"]
    return names


def scenes_with_reference(names: list[str], width: int, height: int, rays: int) -> Iterator:
    """Per scene: (name, its own settings, a renderer, the reference, its mask)."""
    for name in names:
        scene = load_scene(scene_path(name))
        base = scene.render_settings()
        renderer = Renderer(scene, base.replace(width=width, height=height))
        ref, mask, _ = reference(renderer, base, width, height, rays, measure_noise=False)
        yield name, base, renderer, ref, mask


def passes_in_turn(
    names: list[str],
    changes: dict,
    setting: str,
    values: tuple,
    passes: tuple,
    rounds: int,
    frames: int,
) -> Iterator[tuple[str, int, str, list[str]]]:
    """Per scene (its own settings with ``changes``) and value of ``setting``: the scene,
    its triangles, the value and one cell per pass of ``passes`` and the sum of all
    passes, "median [min .. max]" in ms over ``rounds`` rounds (each renders every
    value in turn, its medians of ``frames`` frames), so drift hits all values alike."""
    for name in names:
        scene = load_scene(scene_path(name))
        base = scene.render_settings().replace(**changes)
        r = Renderer(scene, base)
        times: dict[tuple, list[float]] = {}
        for _ in range(rounds):
            for v in values:
                t = timed_frames(r, base.replace(**{setting: v}), frames)
                for p in passes:
                    times.setdefault((v, p), []).append(t["passes"].get(p, 0.0))
                times.setdefault((v, "sum"), []).append(t["sum_pass_ms"])
        for v in values:
            cells = []
            for p in (*passes, "sum"):
                ms = times[(v, p)]
                cells.append(f"{statistics.median(ms):.1f} [{min(ms):.1f} .. {max(ms):.1f}]")
            yield name, r.triangle_count, v, cells


def measured_in_turn(r, ref, mask, settings: list, rounds: int, frames: int) -> list[dict]:
    """Per entry of ``settings``, all rendered in turn ``rounds`` times (so drift hits
    them alike): each round's AO pass and sum of the passes in ms ("ao", "sum") and the
    errors after the blur against ``ref`` where ``mask`` and the frame are covered
    ("err", taken in the first round: the AO is the same every round), and every pass's
    time per round ("passes": name -> list, in the order the frame runs them)."""
    out: list[dict] = [{"ao": [], "sum": [], "passes": {}} for _ in settings]
    for k in range(rounds):
        for s, o in zip(settings, out, strict=True):
            t = timed_frames(r, s, frames, outputs=("ao", "surface"))
            if k == 0:
                o["err"] = errors(r.ao(blurred=s.blur), ref.ao, mask & r.surface()[0])
            o["ao"].append(t["passes"]["ao"])
            o["sum"].append(t["sum_pass_ms"])
            for name, ms in t["passes"].items():
                o["passes"].setdefault(name, []).append(ms)
    return out


def in_turn_parser(doc: str) -> argparse.ArgumentParser:
    """The options every in-turn comparison takes (its docstring's first line as help)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--size", default="192x144")
    ap.add_argument("--scenes", default="default,thin,open,bunny")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--frames", type=int, default=5)
    return ap


def print_in_turn(args, changes: dict, setting: str, values: tuple, passes: tuple, *cells):
    """passes_in_turn over the scenes and at the size of ``args``, printed as table
    rows: scene, triangles, ``cells``, the value, then the passes' cells. A bad
    --size raises PsraoError before any render."""
    w, h = parse_size(args.size, "--size")
    rows = passes_in_turn(
        scene_names(args.scenes),
        {"width": w, "height": h, **changes},
        setting,
        values,
        passes,
        args.rounds,
        args.frames,
    )
    for name, triangles, value, times in rows:
        print("| " + " | ".join([name, str(triangles), *cells, value, *times]) + " |")
