#!/usr/bin/env bash
# What the 3D-view tests need from Debian: offscreen OpenGL for MuJoCo (EGL on Mesa; OSMesa as
# the other choice) and a headless Chromium for the browser view (tests/viz/).
# Usage (as root): bash scripts/install_gl_chromium.sh
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends \
  libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libosmesa6 \
  chromium fonts-dejavu-core
