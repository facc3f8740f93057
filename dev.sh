#!/usr/bin/env bash
# One entry point that sets everything up on a fresh Debian/Ubuntu machine, then runs.
#   ./dev.sh render [psrao render flags]   render the default scene to out/default.png
#   ./dev.sh test   [pytest args]          lint (ruff) and run the test suite
#   ./dev.sh psrao  ARGS...                any psrao command inside the environment
#   ./dev.sh python ARGS...                python inside it (examples/pygfx_ao.py)
# It creates .venv (pip install -e .[dev]) and, when no Vulkan adapter is found,
# installs Mesa's software Vulkan driver (lavapipe) with apt where that is possible;
# for `psrao bench`, also glmark2-data (the bench's bunny mesh).
set -euo pipefail
cd "$(dirname "$0")"
VENV=${PSRAO_VENV:-.venv}
PY=${PYTHON:-python3}

say() { printf '[dev.sh] %s\n' "$*" >&2; }

as_root() {
    if [ "$(id -u)" = 0 ]; then "$@"; elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then sudo "$@"; else return 1; fi
}

apt_install() {  # apt_install PKG...: install the missing ones, if apt is usable
    local missing=()
    for p in "$@"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
    [ ${#missing[@]} -eq 0 ] && return 0
    if ! command -v apt-get >/dev/null; then return 1; fi
    say "installing ${missing[*]} with apt"
    as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null &&
        as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
}

setup_python() {
    if ! "$PY" -c 'import sys; assert sys.version_info >= (3, 11)' 2>/dev/null; then
        say "need Python >= 3.11 as '$PY' (set PYTHON=...)"; exit 2
    fi
    if [ ! -x "$VENV/bin/python" ]; then
        if ! "$PY" -m venv "$VENV" 2>/dev/null; then
            apt_install python3-venv || { say "cannot create a venv: install python3-venv"; exit 2; }
            rm -rf "$VENV"; "$PY" -m venv "$VENV"
        fi
    fi
    local stamp="$VENV/.installed"
    if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
        say "installing the package and its dependencies into $VENV"
        "$VENV/bin/python" -m pip install -q --upgrade pip
        "$VENV/bin/python" -m pip install -q -e ".[dev,bench]"
        touch "$stamp"
    fi
}

adapter_ok() {
    XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp} "$VENV/bin/python" - <<'PY' 2>/dev/null
import sys, wgpu
try:
    a = wgpu.gpu.request_adapter_sync()
except Exception:
    sys.exit(1)
sys.exit(0 if a is not None and a.info.get("backend_type") != "OpenGL" else 1)
PY
}

setup_gpu() {
    if adapter_ok; then return 0; fi
    say "no Vulkan adapter found; trying Mesa's software driver (mesa-vulkan-drivers)"
    if apt_install mesa-vulkan-drivers && adapter_ok; then return 0; fi
    say "no GPU adapter: install a Vulkan driver (Debian/Ubuntu: sudo apt-get install mesa-vulkan-drivers)"
    exit 3
}

export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
cmd=${1:-help}; shift || true
case "$cmd" in
    render)
        setup_python; setup_gpu
        mkdir -p out
        exec "$VENV/bin/psrao" render -o out/default.png "$@"
        ;;
    test)
        setup_python; setup_gpu
        apt_install xvfb || say "xvfb not installed: the window test will be skipped"
        "$VENV/bin/ruff" check .
        "$VENV/bin/ruff" format --check .
        exec "$VENV/bin/python" -m pytest "$@"
        ;;
    psrao)
        setup_python; setup_gpu
        if [ "${1:-}" = bench ]; then  # the bench's bunny scene reads Debian's glmark2-data
            apt_install glmark2-data || say "glmark2-data not installed: the bench skips the bunny"
        fi
        exec "$VENV/bin/psrao" "$@"
        ;;
    python)
        setup_python; setup_gpu
        exec "$VENV/bin/python" "$@"
        ;;
    *)
        sed -n '2,8p' "$0"; exit 2
        ;;
esac
