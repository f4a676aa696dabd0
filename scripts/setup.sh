#!/usr/bin/env bash
# One-time set-up of a navlab checkout: ONNX Runtime for the contextual_mapper
# plugin, in a project-local virtual environment (.venv/), never in the system's
# Python — stock Debian and Ubuntu refuse `pip install` there (PEP 668,
# "externally-managed-environment"). The library's path is recorded in
# .navlab/onnxruntime-path, where the plugin looks first (after $ORT_DYLIB_PATH),
# so nothing has to be activated afterwards.
#
#   scripts/setup.sh            # then: cargo build --release
#   PYTHON=/usr/bin/python3 scripts/setup.sh    # a particular interpreter
#
# Re-running it is cheap: an existing .venv with the right version is kept.
set -euo pipefail
cd "$(dirname "$0")/.."

ORT_VERSION=1.32.0
PYTHON=${PYTHON:-python3}
VENV=.venv

if ! command -v "$PYTHON" >/dev/null; then
    echo "setup: $PYTHON not found; install Python 3 (Debian/Ubuntu: apt-get install python3 python3-venv)" >&2
    exit 1
fi

# Debian splits venv and ensurepip out of python3 (python3-venv): install it when
# we may, else say exactly what is missing.
if ! "$PYTHON" -c 'import venv, ensurepip' 2>/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "== installing python3-venv (Debian's venv and ensurepip for $PYTHON)"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
    else
        echo "setup: $PYTHON has no venv/ensurepip module; run: sudo apt-get install python3-venv" >&2
        exit 1
    fi
fi

if [ ! -x "$VENV/bin/python" ]; then
    echo "== creating $VENV with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv "$VENV"
fi

have=$("$VENV/bin/python" -c 'import onnxruntime; print(onnxruntime.__version__)' 2>/dev/null || true)
if [ "$have" != "$ORT_VERSION" ]; then
    echo "== installing onnxruntime==$ORT_VERSION into $VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "onnxruntime==$ORT_VERSION"
fi

pkg=$("$VENV/bin/python" -c 'import onnxruntime, os; print(os.path.dirname(onnxruntime.__file__))')
lib=$(ls "$pkg"/capi/libonnxruntime.so* 2>/dev/null | grep -v providers | sort | tail -n 1 || true)
if [ -z "$lib" ] || [ ! -f "$lib" ]; then
    echo "setup: the onnxruntime package at $pkg has no capi/libonnxruntime.so*" >&2
    exit 1
fi
mkdir -p .navlab
echo "$(cd "$(dirname "$lib")" && pwd)/$(basename "$lib")" > .navlab/onnxruntime-path
echo "== ONNX Runtime $ORT_VERSION: $(cat .navlab/onnxruntime-path) (recorded in .navlab/onnxruntime-path)"
