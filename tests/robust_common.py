"""Shared pieces of the robustness suite (tests/test_robust_*.py): skips, generators, renders."""

from __future__ import annotations

import gpu_harness
import numpy as np
import pytest
from hypothesis import HealthCheck, settings

requires_gpu = pytest.mark.skipif(not gpu_harness.available(), reason="no wgpu adapter")
gpu = [pytest.mark.gpu, requires_gpu]

# One profile for every property test: GPU dispatches are slow to shrink, so a
# modest number of examples, each a batch of thousands of inputs.
FAST = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def log_uniform(rng, lo_exp, hi_exp, n):
    """10^U(lo_exp, hi_exp), the magnitude distribution of pbrt-v4's shapes tests."""
    return 10.0 ** rng.uniform(lo_exp, hi_exp, n)


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def aim(rng, target, dist, n_dirs=None):
    """Float32 rays from random points at ``dist`` from ``target`` towards it."""
    target = np.asarray(target, np.float64)
    n = len(target)
    u = unit_vectors(rng, n) if n_dirs is None else n_dirs
    o = (target + np.asarray(dist)[..., None] * u).astype(np.float32)
    d = (target - o.astype(np.float64)).astype(np.float32)
    return o, d
