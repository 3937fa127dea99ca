#!/usr/bin/env bash
# Installs the Debian packages that only the benchmarks need (peers run beside damprig),
# currently LIGGGHTS for the particle-damper DEM comparison (bench/liggghts/). Idempotent:
# when everything is present it returns at once without touching apt. Run as root (or with
# sudo available).
set -euo pipefail

packages=(
  # LIGGGHTS 3.8 (DEM peer for bench/liggghts/run.sh)
  liggghts
  # libFuzzer for bench/fuzz.sh
  clang libclang-rt-14-dev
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

echo "damprig setup-bench: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
