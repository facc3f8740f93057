"""A file browser drawn with ImGui itself, for machines without a native dialog helper.

Linux native dialogs (portable_file_dialogs) need zenity or kdialog; where
neither is installed the inspector opens this one instead: the folders and the
scene and mesh files of a directory, click a folder to enter it, a file to open it.
"""

from __future__ import annotations

import os
from pathlib import Path

from imgui_bundle import imgui

from wgpu_psrao.scene import MESH_FORMATS

OPENABLE = (".toml", *MESH_FORMATS)


def list_entries(folder: Path) -> tuple[list[Path], list[Path]]:
    """(sub-folders, openable files) of ``folder``, sorted, hidden ones left out."""
    dirs, files = [], []
    try:
        with os.scandir(folder) as it:
            for e in it:
                if e.name.startswith("."):
                    continue
                try:
                    if e.is_dir():
                        dirs.append(Path(e.path))
                    elif e.name.lower().endswith(OPENABLE):
                        files.append(Path(e.path))
                except OSError:
                    continue
    except OSError:
        pass
    return sorted(dirs), sorted(files)


class FileBrowser:
    def __init__(self) -> None:
        self.folder: Path | None = None  # None: closed
        self.rects: dict[str, tuple[float, float, float, float]] = {}  # entry -> screen rect

    @property
    def is_open(self) -> bool:
        return self.folder is not None

    def open(self, start: str | Path | None = None) -> None:
        start = Path(start or os.getcwd()).expanduser()
        self.folder = start if start.is_dir() else start.parent

    def draw(self) -> Path | None:
        """Draw the browser window; returns the file chosen this frame, if any."""
        if self.folder is None:
            return None
        chosen = None
        imgui.set_next_window_size(imgui.ImVec2(420, 360), imgui.Cond_.first_use_ever.value)
        expanded, keep = imgui.begin("Open a scene or mesh", True)
        if expanded:
            imgui.text_wrapped(str(self.folder))
            if imgui.button("..") and self.folder.parent != self.folder:
                self.folder = self.folder.parent
            imgui.same_line()
            imgui.text_disabled(f"({', '.join(OPENABLE)})")
            imgui.begin_child("entries")
            dirs, files = list_entries(self.folder)
            self.rects = {}
            for d in dirs:
                if imgui.selectable(f"[{d.name}]", False)[0]:
                    self.folder = d
                self._record(d.name + "/")
            for f in files:
                if imgui.selectable(f.name, False)[0]:
                    chosen = f
                self._record(f.name)
            imgui.end_child()
        imgui.end()
        if chosen is not None or not keep:
            self.folder = None
        return chosen

    def _record(self, name: str) -> None:
        lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        self.rects[name] = (lo.x, lo.y, hi.x, hi.y)
