"""Shared test set-up: a GPU check done once, seeded numpy, small images."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")
os.environ.setdefault("RENDERCANVAS_FORCE_OFFSCREEN", "1")

_PROBE = "import wgpu; a = wgpu.gpu.request_adapter_sync(); print(a.info['device'])"


def _gpu_available() -> tuple[bool, str]:
    # In a subprocess, as pygfx does: a broken driver must not take the test run down.
    try:
        out = subprocess.run(
            [sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        return False, "wgpu adapter probe timed out"
    if out.returncode != 0:
        return False, "no wgpu adapter (install mesa-vulkan-drivers): " + out.stderr.strip()[-200:]
    return True, out.stdout.strip()


GPU_OK, GPU_REASON = _gpu_available()


def pytest_collection_modifyitems(config, items):
    if GPU_OK:
        return
    if os.environ.get("CI"):
        # In CI a missing adapter is a broken set-up, not a reason to skip.
        raise pytest.UsageError(f"CI needs a wgpu adapter: {GPU_REASON}")
    skip = pytest.mark.skip(reason=GPU_REASON)
    for item in items:
        if "gpu" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _numpy_errors():
    with np.errstate(all="raise"):
        yield
