"""Every command is present in a minimal install and names the extra it needs.

A minimal install is simulated in a subprocess by an import hook that makes the
extra's modules missing (ModuleNotFoundError, as for a module not installed),
not by uninstalling anything.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from wgpu_psrao.cli import EXTRAS, SUBCOMMANDS

# Runs `psrao ARGS` (or a script) with the modules named in argv[1] made missing.
_BLOCKED_RUN = textwrap.dedent(
    """
    import runpy, sys
    BLOCK = set(filter(None, sys.argv[1].split(",")))

    class Missing:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCK:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, Missing())
    for m in [m for m in sys.modules if m.split(".")[0] in BLOCK]:
        del sys.modules[m]
    if sys.argv[2].endswith(".py"):
        sys.argv = sys.argv[2:]
        runpy.run_path(sys.argv[0], run_name="__main__")
    else:
        from wgpu_psrao.cli import main
        sys.exit(main(sys.argv[2:]))
    """
)


def run_without(modules: list[str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", _BLOCKED_RUN, ",".join(modules), *args],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "COLUMNS": "200"},  # help text unwrapped
    )


def test_every_command_with_an_extra_is_described():
    assert set(EXTRAS) <= set(SUBCOMMANDS)
    assert {"gui", "reference", "bench"} <= set(EXTRAS)


@pytest.mark.parametrize(
    "command, args",
    [("gui", []), ("gui", ["--help"]), ("reference", ["--export", "x"]), ("bench", ["--quick"])],
)
def test_command_without_its_extra_exits_2_naming_it(command, args):
    extra, modules = EXTRAS[command]
    # every module of the extra missing, and each one alone
    for blocked in [list(modules), *([m] for m in modules)]:
        proc = run_without(blocked, command, *args)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2, proc.stderr
        assert len(lines) == 1, lines
        assert f"pip install 'wgpu-psrao[{extra}]'" in lines[0]
        assert blocked[0] in lines[0]
        assert "invalid choice" not in proc.stderr


def test_help_lists_every_command_and_what_to_install():
    proc = run_without(["imgui_bundle", "embreex"], "--help")
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    for name in SUBCOMMANDS:
        assert f"\n    {name}" in text
    assert "wgpu-psrao[gui]" in text and "wgpu-psrao[reference]" in text


def test_with_the_extra_installed_the_real_command_runs():
    pytest.importorskip("imgui_bundle")
    proc = run_without([], "gui", "--help")
    assert proc.returncode == 0 and "--resolution-scale" in proc.stdout, proc.stderr


def test_pygfx_bridge_without_pygfx_names_the_extra(tmp_path):
    script = tmp_path / "uses_bridge.py"
    script.write_text("import wgpu_psrao.pygfx\n")
    proc = run_without(["pygfx"], str(script))
    assert proc.returncode == 1  # an ImportError, raised to the caller's program
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("ModuleNotFoundError") and "pip install 'wgpu-psrao[pygfx]'" in last


def test_example_without_pygfx_exits_2_naming_the_extra(tmp_path):
    from pathlib import Path

    example = Path(__file__).resolve().parent.parent / "examples" / "pygfx_ao.py"
    proc = run_without(["pygfx"], str(example), "-o", str(tmp_path / "x.png"))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "pip install 'wgpu-psrao[pygfx]'" in lines[0]
    assert not (tmp_path / "x.png").exists()
