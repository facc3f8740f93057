"""The project's own exception types.

Every way in (scene files, mesh files, flags, settings files, the Python API)
raises :class:`PsraoError` subclasses with a one-line message that names the
culprit (file, key or flag) and what is wrong. The CLI turns them into exit
status 2 (bad input) or 3 (device problems) without a traceback.
"""

from __future__ import annotations


class PsraoError(Exception):
    """Base class of every error this package raises on purpose."""

    exit_code = 2


class InputError(PsraoError):
    """Bad input: a file, a scene key, a flag or a setting."""

    exit_code = 2


class DeviceError(PsraoError):
    """No adapter, a missing feature, a shader or validation error, a lost device."""

    exit_code = 3


def one_line(text: str) -> str:
    """``text`` with control characters escaped (a key read from a file may hold a
    newline), so a message stays one line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def culprit(where: str, what: str) -> InputError:
    """Build an InputError whose message starts with the culprit, on one line."""
    return InputError(f"{one_line(where)}: {one_line(what)}")
