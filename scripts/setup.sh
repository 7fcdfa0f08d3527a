#!/usr/bin/env bash
# Set up the project on a fresh Debian machine: system packages, .venv at the repo
# root, and the package with its test tools. Safe to rerun: it skips what is done.
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# Offscreen OpenGL without a GPU (EGL, with OSMesa as the fallback), libusb (open3d's
# library loads it), and python3-venv where Debian's python3 lacks `venv`/`ensurepip`.
packages=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libosmesa6 libusb-1.0-0)
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || packages+=(python3-venv)
missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing with apt: ${missing[*]}"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}" >/dev/null
fi

[ -x .venv/bin/python ] || python3 -m venv .venv

# Reinstall only when the dependencies changed.
stamp=".venv/.installed-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -f "$stamp" ]; then
    echo "installing the project into .venv (torch is large: a few minutes)"
    .venv/bin/pip install --quiet --disable-pip-version-check -e '.[dev]' 2>&1 \
        | grep -v "is ignored: it is neither a file nor a directory" || true
    # pyrender pins PyOpenGL 3.1.0, whose OSMesa support is broken; 3.1.10 runs both EGL
    # and OSMesa (pip warns about the pin; the project does not run `pip check`).
    .venv/bin/pip install --quiet --disable-pip-version-check PyOpenGL==3.1.10 2>&1 \
        | grep -v -e "is ignored: it is neither" -e "dependency" -e "pyrender 0.1.45 requires" \
        || true
    .venv/bin/python -c "import planners.exact, torch, torchvision, trimesh, pyrender, open3d" \
        || { echo "setup: the install failed" >&2; exit 1; }
    rm -f .venv/.installed-*
    touch "$stamp"
fi
