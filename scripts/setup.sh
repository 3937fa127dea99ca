#!/usr/bin/env bash
# Installs exactly the Debian 12 packages damprig needs. Idempotent: when everything is
# present it returns at once without touching apt. Run as root (or with sudo available).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # libraries
  libfftw3-dev libeigen3-dev libhdf5-dev libsndfile1-dev libasound2-dev zlib1g-dev libmatio-dev
  libcli11-dev catch2 libtomlplusplus-dev nlohmann-json3-dev libfmt-dev
  # peers and tools the tests run live
  hdf5-tools python3 python3-numpy python3-scipy python3-h5py alsa-utils
  libopenmpi-dev openmpi-bin
  # the HTML report: node for the npm-pinned charting library and browser tests, Chromium
  # (Debian's npm is installed below only when the nodejs build does not bring its own)
  nodejs chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -ne 0 ]; then
  echo "damprig setup: installing ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The report's npm packages (uPlot, inlined into every report; playwright-core for the browser
# tests), exactly as pinned by web/package-lock.json. Skipped while node_modules is newer.
web="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/web"
if [ -f "$web/package-lock.json" ] && { [ ! -d "$web/node_modules" ] ||
     [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; }; then
  if ! command -v npm >/dev/null; then
    echo "damprig setup: installing npm" >&2
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; else SUDO=""; fi
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm >/dev/null
  fi
  echo "damprig setup: npm ci in web/" >&2
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
