#!/usr/bin/env bash
# Installs exactly the Debian 12 packages damprig needs. Idempotent: when everything is
# present it returns at once without touching apt. Run as root (or with sudo available).
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # libraries
  libfftw3-dev libeigen3-dev libhdf5-dev libsndfile1-dev libasound2-dev
  libcli11-dev catch2 libtomlplusplus-dev nlohmann-json3-dev libfmt-dev
  # peers and tools the tests run live
  hdf5-tools python3 python3-numpy python3-scipy python3-h5py alsa-utils
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "damprig setup: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
