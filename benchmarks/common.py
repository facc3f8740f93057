"""What the benchmark scripts share: the bench scenes they are asked for, each with a
renderer and the Embree reference at its points (the bench's `reference`)."""

from __future__ import annotations

from collections.abc import Iterator

from wgpu_psrao import Renderer, load_scene
from wgpu_psrao.bench import scene_path
from wgpu_psrao.bench.runner import reference
from wgpu_psrao.bench.scenes import BUNNY


def scene_names(raw: str) -> list[str]:
    """The comma-separated scene names, without the bunny where its mesh is missing."""
    return [s for s in raw.split(",") if s != "bunny" or BUNNY.exists()]


def scenes_with_reference(names: list[str], width: int, height: int, rays: int) -> Iterator:
    """Per scene: (name, its own settings, a renderer, the reference, its mask)."""
    for name in names:
        scene = load_scene(scene_path(name))
        base = scene.render_settings()
        renderer = Renderer(scene, base.replace(width=width, height=height))
        ref, mask, _ = reference(renderer, base, width, height, rays)
        yield name, base, renderer, ref, mask
