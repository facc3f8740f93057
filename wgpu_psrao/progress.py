"""A tiny text progress bar for long CPU jobs (no tqdm dependency).

Usage, as the ``progress`` callback of :func:`wgpu_psrao.reference.reference_ao`::

    with ProgressBar(label="reference") as bar:
        reference_ao(..., progress=bar)
"""

from __future__ import annotations

import sys
import time
from typing import Self, TextIO

__all__ = ["ProgressBar", "format_progress"]


def format_progress(done: int, total: int, elapsed: float, width: int = 20) -> str:
    """Render ``[#####.....]  42% 1.2 s``; ``total <= 0`` counts as finished."""
    frac = 1.0 if total <= 0 else min(max(done / total, 0.0), 1.0)
    filled = int(frac * width)  # floor: the bar is full only when done == total
    bar = "#" * filled + "." * (width - filled)
    return f"[{bar}] {int(frac * 100):3d}% {elapsed:.1f} s"


class ProgressBar:
    """Redraws one line on ``stream`` (default stderr) with ``\\r``.

    Writes nothing unless the stream is a TTY or ``force`` is true, so logs and
    CI output stay clean. Redraws are throttled to ``min_interval`` seconds,
    except the final one (done == total), which is always drawn.
    Callable: ``bar(done, total)`` is ``bar.update(done, total)``.
    """

    def __init__(
        self,
        label: str = "",
        *,
        width: int = 20,
        stream: TextIO | None = None,
        force: bool = False,
        min_interval: float = 0.1,
    ) -> None:
        self.label = label
        self.width = width
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(force or (isatty is not None and isatty()))
        self.min_interval = min_interval
        self._start = time.perf_counter()
        self._last_draw = -float("inf")
        self._drawn = False

    def update(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if done < total and now - self._last_draw < self.min_interval:
            return
        self._last_draw = now
        prefix = f"{self.label} " if self.label else ""
        self.stream.write(
            "\r" + prefix + format_progress(done, total, now - self._start, self.width)
        )
        self.stream.flush()
        self._drawn = True

    __call__ = update

    def close(self) -> None:
        """End the line (only if something was drawn)."""
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
