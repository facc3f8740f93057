"""Orbit, pan and zoom of a :class:`~wgpu_psrao.camera.Camera` from pointer and key events.

Left drag orbits about the target, right or middle drag (or shift + left) pans,
the wheel zooms; arrow keys orbit, shift + arrows pan, + / - or PageUp /
PageDown zoom and ``r`` resets. The camera's own up vector is the orbit axis
and the pitch stops short of it, so the view never flips. All in float64.
"""

from __future__ import annotations

import math

import numpy as np

from wgpu_psrao.camera import Camera

ORBIT_DEG_PER_PX = 0.4
KEY_ORBIT_DEG = 5.0
KEY_PAN_FRACTION = 0.05  # of the view height at the target distance
ZOOM_PER_WHEEL = 1.0015  # per wheel unit (rendercanvas: ~100 per notch)
KEY_ZOOM = 1.15
MIN_POLAR_DEG = 1.0  # closest approach of the view direction to the up axis


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``v`` about the unit ``axis``."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1.0 - c)


class CameraControl:
    def __init__(self, camera: Camera):
        self.home = camera.validate()
        self.camera = self.home
        self._drag: tuple[str, float, float] | None = None
        self.version = 0  # bumps on every change (the GUI re-renders on it)

    # ------------------------------------------------------------- motions
    def _set(self, eye, target) -> None:
        cam = Camera(
            tuple(map(float, eye)), tuple(map(float, target)), self.camera.up, self.camera.fov_y
        )
        self.camera = cam.validate()
        self.version += 1

    def reset(self, camera: Camera | None = None) -> None:
        if camera is not None:
            self.home = camera.validate()
        self.camera = self.home
        self.version += 1

    def orbit(self, yaw_deg: float, pitch_deg: float) -> None:
        cam = self.camera
        eye, target = np.array(cam.eye), np.array(cam.target)
        up = np.array(cam.up) / np.linalg.norm(cam.up)
        off = eye - target
        dist = np.linalg.norm(off)
        off = _rotate(off, up, math.radians(-yaw_deg))
        polar = math.degrees(math.acos(np.clip(np.dot(off / dist, up), -1.0, 1.0)))
        new_polar = float(np.clip(polar - pitch_deg, MIN_POLAR_DEG, 180.0 - MIN_POLAR_DEG))
        right = np.cross(up, off)
        if np.linalg.norm(right) > 0:
            right /= np.linalg.norm(right)
            off = _rotate(off, right, math.radians(polar - new_polar))
        self._set(target + off, target)

    def pan(self, dx_px: float, dy_px: float, view_height_px: float) -> None:
        """Move eye and target in the view plane so the scene follows the pointer."""
        cam = self.camera
        r, u, _ = cam.basis()
        dist = float(np.linalg.norm(np.array(cam.eye) - np.array(cam.target)))
        per_px = 2.0 * dist * math.tan(math.radians(cam.fov_y) / 2.0) / max(view_height_px, 1.0)
        move = (-dx_px * r + dy_px * u) * per_px
        self._set(np.array(cam.eye) + move, np.array(cam.target) + move)

    def zoom(self, factor: float) -> None:
        """Distance to the target times ``factor`` (> 1 moves away)."""
        cam = self.camera
        eye, target = np.array(cam.eye), np.array(cam.target)
        off = (eye - target) * factor
        home_dist = np.linalg.norm(np.array(self.home.eye) - np.array(self.home.target))
        dist = np.linalg.norm(off)
        lo, hi = home_dist * 1e-4, home_dist * 1e4
        if dist < lo or dist > hi:
            off *= np.clip(dist, lo, hi) / dist
        self._set(target + off, target)

    # -------------------------------------------------------------- events
    def handle_event(self, event: dict, view_rect: tuple[float, float, float, float]) -> bool:
        """Apply one rendercanvas event; ``view_rect`` = (x, y, w, h) in logical pixels.
        Returns whether the camera changed."""
        kind = event["event_type"]
        before = self.version
        x0, y0, w, h = view_rect
        if kind == "pointer_down":
            x, y = event["x"], event["y"]
            if x0 <= x < x0 + w and y0 <= y < y0 + h:
                shift = "Shift" in event.get("modifiers", ())
                mode = "orbit" if event["button"] == 1 and not shift else "pan"
                self._drag = (mode, x, y)
        elif kind == "pointer_up":
            self._drag = None
        elif kind == "pointer_move" and self._drag is not None:
            mode, px, py = self._drag
            dx, dy = event["x"] - px, event["y"] - py
            if dx or dy:
                if mode == "orbit":
                    self.orbit(dx * ORBIT_DEG_PER_PX, -dy * ORBIT_DEG_PER_PX)
                else:
                    self.pan(dx, dy, h)
                self._drag = (mode, event["x"], event["y"])
        elif kind == "wheel":
            x, y = event["x"], event["y"]
            if x0 <= x < x0 + w and y0 <= y < y0 + h and event["dy"]:
                self.zoom(ZOOM_PER_WHEEL ** event["dy"])
        elif kind == "key_down":
            self._key(event["key"], "Shift" in event.get("modifiers", ()), h)
        return self.version != before

    def _key(self, key: str, shift: bool, view_h: float) -> None:
        arrows = {
            "ArrowLeft": (-1, 0),
            "ArrowRight": (1, 0),
            "ArrowUp": (0, 1),
            "ArrowDown": (0, -1),
        }
        if key in arrows:
            ax, ay = arrows[key]
            if shift:
                step = KEY_PAN_FRACTION * view_h
                self.pan(-ax * step, ay * step, view_h)
            else:
                self.orbit(ax * KEY_ORBIT_DEG, ay * KEY_ORBIT_DEG)
        elif key in ("+", "=", "PageUp"):
            self.zoom(1.0 / KEY_ZOOM)
        elif key in ("-", "_", "PageDown"):
            self.zoom(KEY_ZOOM)
        elif key in ("r", "R"):
            self.reset()
