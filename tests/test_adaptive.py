"""psrao's ``--adaptive``: a pixel marches its directions after the first only where
another pixel of its 16x16 tile found its first one occluded (docs/march.md,
"Directions where they are needed")."""

from __future__ import annotations

import numpy as np
import pytest
from robust_common import gpu

from wgpu_psrao import Camera, Renderer, Scene, load_scene
from wgpu_psrao.oracles import plane_triangles
from wgpu_psrao.passes.occlusion import ADAPTIVE_TILE
from wgpu_psrao.settings import Settings

pytestmark = gpu
# no guard band: the tiles are those of the image's grid
SMALL = Settings(width=96, height=72, samples=8, storage="float", blur=False, guard_band=0)


def others_hit(first: np.ndarray, mask: np.ndarray, tile: int) -> np.ndarray:
    """Per pixel: whether another covered pixel of its tile has its first direction
    occluded (the first direction's AO below 1)."""
    hit = ((first < 1.0) & mask).astype(np.int64)
    h, w = hit.shape
    hp, wp = -(-h // tile) * tile, -(-w // tile) * tile
    padded = np.zeros((hp, wp), np.int64)
    padded[:h, :w] = hit
    per_tile = padded.reshape(hp // tile, tile, wp // tile, tile).sum(axis=(1, 3))
    return (np.repeat(np.repeat(per_tile, tile, 0), tile, 1)[:h, :w] - hit) > 0


@pytest.mark.parametrize(
    ("march", "layers"), [("linear", 1), ("linear", 2), ("linear", 3), ("hierarchical", 2)]
)
def test_adaptive_is_the_first_direction_in_open_tiles_and_every_direction_elsewhere(march, layers):
    # bit for bit: where another pixel of the tile found its first direction occluded
    # the pixel's AO is that of all its directions, elsewhere that of its first alone
    # (the first direction of N is the one direction of a render with N = 1: so with
    # the R2 sequence; the lattice's N points are other points for each N)
    s = SMALL.replace(march=march, layers=layers, directions="r2")
    r = Renderer(load_scene(), s)
    r.render(settings=s, outputs=("ao", "surface"))
    every = r.ao().copy()
    mask = r.surface()[0]
    r.render(settings=s.replace(samples=1), outputs=("ao",))
    first = r.ao().copy()
    r.render(settings=s.replace(adaptive=True), outputs=("ao",))
    adaptive = r.ao()
    busy = others_hit(first, mask, ADAPTIVE_TILE)
    assert np.array_equal(adaptive[busy], every[busy])
    assert np.array_equal(adaptive[~busy], first[~busy])
    # the rule saves work here: some tiles are open, and in some of them a pixel's
    # other directions would have found an occluder
    assert (mask & ~busy).sum() > 500 and np.any((every != first) & ~busy & mask)


def test_adaptive_does_not_change_the_frame_without_it():
    # off (the default), the AO is the thesis' march's, every direction of every pixel
    assert Settings().adaptive is False
    s = SMALL.replace(samples=4)
    r = Renderer(load_scene(), s)
    r.render(settings=s, outputs=("ao",))
    a = r.ao().copy()
    plan = r.plan(outputs=("ao",))
    assert not plan.adaptive and r.pass_for("ao", plan).workgroup(plan) == 8
    plan = r.plan(settings=s.replace(adaptive=True), outputs=("ao",))
    assert plan.adaptive and r.pass_for("ao", plan).workgroup(plan) == ADAPTIVE_TILE
    r.render(settings=s, outputs=("ao",))
    assert np.array_equal(r.ao(), a)


@pytest.mark.parametrize("march", ["linear", "hierarchical"])
def test_adaptive_keeps_an_open_plane_open(march):
    # every first direction open: every pixel keeps it alone, and A = 1 exactly
    cam = Camera((0.3, 1.6, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 50.0)
    scene = Scene.from_triangles(plane_triangles(40.0, divisions=8), cam, name="plane")
    s = SMALL.replace(march=march, adaptive=True, samples=16, radius=0.5)
    r = Renderer(scene, s)
    r.render(outputs=("ao", "surface"))
    mask = r.surface()[0]
    assert mask.sum() > 1000 and np.all(r.ao()[mask] == 1.0)


@pytest.mark.parametrize(
    ("march", "directions"),
    [("linear", "r2"), ("linear", "lattice"), ("hierarchical", "lattice")],
)
def test_adaptive_is_an_unbiased_estimate(march, directions):
    # the count depends on the other pixels' first directions, not on the pixel's own:
    # over seeds the mean AO of the covered pixels agrees with all directions' within
    # the spread of the seeds' means. With the lattice the first direction is a
    # random one of its points (PsAoRay.start): the point next to the cell every
    # pixel starts in would put every open tile's one direction in one corner of
    # the hemisphere
    s = SMALL.replace(samples=4, march=march, directions=directions)
    r = Renderer(load_scene(), s)
    means = {False: [], True: []}
    for seed in range(6):
        for adaptive in (False, True):
            r.render(settings=s.replace(seed=seed, adaptive=adaptive), outputs=("ao", "surface"))
            mask = r.surface()[0]
            means[adaptive].append(float(r.ao()[mask].mean()))
    a, b = np.array(means[False]), np.array(means[True])
    spread = np.sqrt((a.var(ddof=1) + b.var(ddof=1)) / len(a))
    assert abs(a.mean() - b.mean()) <= 3 * spread + 1e-4
