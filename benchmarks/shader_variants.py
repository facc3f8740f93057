"""Benchmark: shader files against the package's own, in one process, rendered in turn.

    python benchmarks/shader_variants.py DIR [DIR ...] [--config CONFIG] [--scenes default]
                                         [--size 192x144] [--rounds 8] [--frames 3] [--rays 0]
                                         [--control]

Each DIR holds ``.wgsl`` files that replace the package's files of the same names
(the others stay as shipped): a variant of a pass or of a library, as a session tries
one. Per scene one renderer per tree, the package's own first, all with the scene's
settings and CONFIG over them (as in benchmarks/in_turn.py); each round renders every
tree's frames in turn, so the machine's drift hits them alike. Per pass: the median
over the rounds of each round's median of frames, and its ratio to the package's;
the sum of the passes with [min .. max] over the rounds; and the AO after the blur:
"same" where it is the package's bit for bit, else its largest difference (with
``--rays N`` also the MAE and bias against the Embree reference of N rays, as in_turn.py).
``--control`` adds a second renderer of the package's own files ("package, again"):
its ratios are the noise a variant's must stand out of.

Why one process: on lavapipe the same shaders timed in two processes a minute apart
read up to 50% apart (a CPU adapter's speed drifts with the machine), as much as the
variants measured in earlier sessions differed; in turn in one process the drift is
mostly shared (the control read 0.98x to 1.15x on the AO pass, 2026-12-23). Not a
test: nothing is asserted; a missing folder, a file that is not one of the package's
shaders or a bad setting exits 2 with one line naming it.
"""

from __future__ import annotations

import statistics
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from common import in_turn_parser, parse_size, scene_names
from in_turn import parse_config

from wgpu_psrao import Renderer, load_scene, shaders
from wgpu_psrao.bench import scene_path
from wgpu_psrao.bench.runner import errors, reference, timed_frames
from wgpu_psrao.errors import PsraoError, culprit
from wgpu_psrao.settings import Settings


def variant_files(folder: str) -> dict[str, str]:
    """The shader files of ``folder`` by name; each must be one of the package's."""
    path = Path(folder)
    if not path.is_dir():
        raise culprit(folder, "is not a folder")
    files = {p.name: p.read_text(encoding="utf-8") for p in sorted(path.glob("*.wgsl"))}
    if not files:
        raise culprit(folder, "holds no .wgsl file")
    known = shaders.shader_files()
    for name in files:
        if name not in known:
            raise culprit(f"{folder}/{name}", "is not one of the package's shader files")
    return files


@contextmanager
def shader_sources(files: dict[str, str]):
    """Shader files read as ``files`` where they name them, while the block runs. A
    Renderer compiles its pipelines at its first render (cached per Renderer), so the
    block must render once."""
    shipped = shaders.read_source

    def read(name: str) -> str:
        return files[name] if name in files else shipped(name)

    shaders.read_source = read
    try:
        yield
    finally:
        shaders.read_source = shipped


def cell(ms: list[float], base: list[float] | None) -> str:
    m = statistics.median(ms)
    if base is None:
        return f"{m:.2f}"
    return f"{m:.2f} ({m / statistics.median(base):.2f}x)"


def main() -> int:
    ap = in_turn_parser(__doc__)
    ap.add_argument("folders", nargs="+", metavar="DIR")
    ap.add_argument("--config", default="")
    ap.add_argument("--rays", type=int, default=0)
    ap.add_argument("--control", action="store_true")
    ap.set_defaults(scenes="default", rounds=8, frames=3)
    args = ap.parse_args()
    try:
        w, h = parse_size(args.size, "--size")
        changes = {"width": w, "height": h, **parse_config(args.config)}
        Settings().replace("--config", **changes)  # a bad name or value: one line, first
        trees = [("package", {})] + [("package, again", {})] * args.control
        trees += [(f, variant_files(f)) for f in args.folders]
        for name in scene_names(args.scenes):
            run_scene(name, changes, trees, args)
    except PsraoError as e:
        print(f"shader_variants.py: error: {e}", file=sys.stderr)
        return e.exit_code
    return 0


def run_scene(name: str, changes: dict, trees: list, args) -> None:
    scene = load_scene(scene_path(name))
    s = scene.render_settings().replace("--config", **changes)
    runs = []
    for label, files in trees:
        with shader_sources(files):
            r = Renderer(scene, s)
            r.render(settings=s, outputs=("ao",))
        runs.append((label, r, r.ao(blurred=s.blur), {}))
    for _ in range(args.rounds):
        for _, r, _, times in runs:
            t = timed_frames(r, s, args.frames)
            for p, ms in t["passes"].items():
                times.setdefault(p, []).append(ms)
            times.setdefault("sum", []).append(t["sum_pass_ms"])
    ref = None
    if args.rays > 0:
        r0 = runs[0][1]
        ref, mask, _ = reference(r0, s, s.width, s.height, args.rays, measure_noise=False)
        covered = mask & r0.surface()[0]
    passes = [p for p in runs[0][3] if p != "sum"]
    head = ["scene", "shaders", *passes, "sum [min .. max]", "AO"]
    head += ["MAE", "bias"] if ref else []
    print(f"\n{name}, {s.width}x{s.height}, {args.config or 'its own settings'}:")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    base_ao, base_times = runs[0][2], runs[0][3]
    for k, (label, _, ao, times) in enumerate(runs):
        against = None if k == 0 else base_times
        cells = [cell(times.get(p, [0.0]), against and against[p]) for p in passes]
        sums = times["sum"]
        spread = f"[{min(sums):.1f} .. {max(sums):.1f}]"
        cells.append(f"{cell(sums, against and against['sum'])} {spread}")
        cells.append(ao_words(ao, base_ao))
        if ref is not None:
            e = errors(ao, ref.ao, covered)
            cells += [f"{e['mae']:.4f}", f"{e['bias']:+.4f}"]
        print("| " + " | ".join([name, label, *cells]) + " |", flush=True)


def ao_words(ao: np.ndarray, base: np.ndarray) -> str:
    """ "same" where ``ao`` is ``base`` bit for bit, else their largest difference."""
    if ao.shape != base.shape:
        return "other shape"
    if np.array_equal(ao, base):
        return "same"
    return f"max diff {float(np.max(np.abs(ao.astype(np.float64) - base))):.2g}"


if __name__ == "__main__":
    sys.exit(main())
