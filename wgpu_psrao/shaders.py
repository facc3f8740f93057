"""WGSL sources: loading, a tiny preprocessor, compilation with file:line errors.

Shaders are files in ``wgsl/`` (shipped as the package ``wgpu_psrao.wgsl``),
one per pass plus shared ``lib_*.wgsl`` and ``storage_*.wgsl`` files, grouped
by role in folders: ``lib/`` (what every pass may include), ``frame/`` (the
passes every frame shares), ``psrao/`` (the thesis' AO: both marches and the
depth pyramid), ``peers/`` (the other AO methods), ``tools/`` (the GUI's blit,
the timestamp probe). A file is named by its file name alone (``ao_pass.wgsl``),
wherever it lives: names are unique across the folders. Two
directives, both WGSL comments so the files stay valid WGSL for editors:

- ``//! include "name.wgsl"`` pastes a file once (later includes are skipped);
  ``{NAME}`` in the name is replaced from the defines.
- ``//!if NAME`` / ``//!if !NAME`` / ``//!else`` / ``//!endif`` keep lines by a
  define's truth; they nest.

``{NAME}`` anywhere else is replaced by a define's value too. ``structs.wgsl``
is virtual: generated from ``structs.py`` so every host-shared struct has one
definition. The defines are part of each pipeline's cache key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache
from importlib import resources

from .errors import DeviceError
from .structs import wgsl_structs

_INCLUDE = re.compile(r'^\s*//!\s*include\s+"([^"]+)"\s*$')
_IF = re.compile(r"^\s*//!if\s+(!?)([A-Za-z_][A-Za-z0-9_]*)\s*$")
_ELSE = re.compile(r"^\s*//!else\s*$")
_ENDIF = re.compile(r"^\s*//!endif\s*$")
_SUBST = re.compile(r"\{([A-Z_][A-Z0-9_]*)\}")

Defines = tuple[tuple[str, object], ...]


@cache
def shader_files() -> dict[str, object]:
    """Every shader file of the package by its name, from all its folders."""
    found: dict[str, object] = {}
    pending = [resources.files("wgpu_psrao.wgsl")]
    while pending:
        folder = pending.pop()
        for entry in folder.iterdir():
            if entry.is_dir():
                pending.append(entry)
            elif entry.name.endswith(".wgsl"):
                if entry.name in found:
                    raise DeviceError(f"shader file name '{entry.name}' is not unique in wgsl/")
                found[entry.name] = entry
    return found


@cache
def read_source(name: str) -> str:
    """The text of one shader file (or the generated structs)."""
    if name == "structs.wgsl":
        return wgsl_structs()
    entry = shader_files().get(name)
    if entry is None:
        raise DeviceError(f"shader file '{name}' not found in wgpu_psrao.wgsl")
    return entry.read_text(encoding="utf-8")


@dataclass(frozen=True)
class ShaderSource:
    name: str
    code: str
    line_map: tuple[tuple[str, int], ...]  # per output line: (file, line in file)

    def locate(self, line: int) -> str:
        if 1 <= line <= len(self.line_map):
            f, n = self.line_map[line - 1]
            return f"{f}:{n}"
        return f"{self.name}:?"


def preprocess(name: str, defines: Defines | dict = ()) -> ShaderSource:
    d = dict(defines)
    out: list[str] = []
    line_map: list[tuple[str, int]] = []
    seen: set[str] = set()

    def subst(text: str, fname: str, lineno: int) -> str:
        def rep(m: re.Match) -> str:
            if m.group(1) not in d:
                raise DeviceError(f"{fname}:{lineno}: undefined shader define {{{m.group(1)}}}")
            return str(d[m.group(1)])

        return _SUBST.sub(rep, text)

    def emit(fname: str) -> None:
        if fname in seen:
            return
        seen.add(fname)
        stack: list[bool] = []  # each level: is this branch active
        for lineno, line in enumerate(read_source(fname).splitlines(), 1):
            if m := _IF.match(line):
                value = bool(d.get(m.group(2), False))
                stack.append(value != (m.group(1) == "!"))
                continue
            if _ELSE.match(line):
                if not stack:
                    raise DeviceError(f"{fname}:{lineno}: //!else without //!if")
                stack[-1] = not stack[-1]
                continue
            if _ENDIF.match(line):
                if not stack:
                    raise DeviceError(f"{fname}:{lineno}: //!endif without //!if")
                stack.pop()
                continue
            if not all(stack):
                continue
            if m := _INCLUDE.match(line):
                emit(subst(m.group(1), fname, lineno))
                continue
            out.append(subst(line, fname, lineno))
            line_map.append((fname, lineno))
        if stack:
            raise DeviceError(f"{fname}: unterminated //!if")

    emit(name)
    # `enable` directives must come before any declaration in WGSL.
    enables = [i for i, line in enumerate(out) if line.strip().startswith("enable ")]
    order = enables + [i for i in range(len(out)) if i not in set(enables)]
    return ShaderSource(
        name, "\n".join(out[i] for i in order) + "\n", tuple(line_map[i] for i in order)
    )


def compile_shader(device, name: str, defines: Defines | dict = ()):
    """Create a shader module; a WGSL error is reported with the shader file and line."""
    import wgpu

    src = preprocess(name, defines)
    label = f"psrao:{name}" + "".join(f":{k}={v}" for k, v in dict(defines).items())
    try:
        return device.create_shader_module(label=label, code=src.code)
    except wgpu.GPUError as e:
        text = str(e)
        m = re.search(r"wgsl:(\d+):(\d+)", text)
        where = src.locate(int(m.group(1))) if m else name
        detail = _first_error_line(text)
        raise DeviceError(f"WGSL error in {where}: {detail}") from None


def _first_error_line(text: str) -> str:
    """naga's own sentence from a wgpu error text (after the "Caused by:" block)."""
    for line in text.splitlines():
        s = line.strip()
        if m := re.match(r"Shader '[^']*' (?:parsing|validation) error: (.*)", s):
            return m.group(1)[:200]
        if s.startswith("error:"):
            return s.removeprefix("error:").strip()[:200]
    lines = [x.strip() for x in text.splitlines() if x.strip()]
    return lines[-1][:200] if lines else "unknown error"
