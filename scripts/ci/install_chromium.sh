#!/usr/bin/env bash
# Headless Chromium for host/tests/report_browser.rs (Debian's package), installed
# only when missing. Runs as root on a fresh Debian-like machine (.ci/run).
set -euo pipefail
for name in chromium chromium-browser google-chrome; do
    if command -v "$name" >/dev/null 2>&1; then
        echo "chromium: $(command -v "$name") already installed"
        exit 0
    fi
done
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq chromium >/dev/null
echo "chromium: installed $(chromium --version 2>/dev/null | head -1)"
