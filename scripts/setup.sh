#!/usr/bin/env bash
# Set up the project on a fresh Debian machine: system packages, .venv at the repo
# root, and the package with its test tools. Safe to rerun: it skips what is done.
set -euo pipefail
cd "$(dirname "$0")/.."

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# Debian's python3 needs python3-venv for `python -m venv` (ensurepip).
if ! python3 -c "import ensurepip, venv" >/dev/null 2>&1; then
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq python3-venv
fi

[ -x .venv/bin/python ] || python3 -m venv .venv

# Reinstall only when the dependencies changed.
stamp=".venv/.installed-$(sha256sum pyproject.toml | cut -c1-16)"
if [ ! -f "$stamp" ]; then
    echo "installing the project into .venv (torch is large: about two minutes)"
    .venv/bin/pip install --quiet --disable-pip-version-check -e '.[dev]' 2>&1 \
        | grep -v "is ignored: it is neither a file nor a directory" || true
    .venv/bin/python -c "import planners.exact, torch, torchvision" \
        || { echo "setup: the install failed" >&2; exit 1; }
    rm -f .venv/.installed-*
    touch "$stamp"
fi
