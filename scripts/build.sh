#!/usr/bin/env bash
# Configures and builds damprig. Usage: scripts/build.sh [release|sanitize] [cmake args...]
# release  -> build/release (Release, warnings as errors)
# sanitize -> build/sanitize (Debug with ASan + UBSan, warnings as errors)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
kind="${1:-release}"
shift || true
case "$kind" in
  release) dir="$here/build/release"; args=(-DCMAKE_BUILD_TYPE=Release) ;;
  sanitize) dir="$here/build/sanitize"; args=(-DCMAKE_BUILD_TYPE=Debug -DDAMPRIG_SANITIZE=ON -DDAMPRIG_BUILD_BENCH=OFF) ;;
  *) echo "usage: scripts/build.sh [release|sanitize]" >&2; exit 2 ;;
esac
jobs="${DAMPRIG_JOBS:-$(nproc)}"
cmake -S "$here" -B "$dir" -G Ninja -DDAMPRIG_WERROR=ON "${args[@]}" "$@" >/dev/null
cmake --build "$dir" -j "$jobs"
