#!/usr/bin/env bash
# Configures and builds damprig.
# Usage: scripts/build.sh [release|sanitize] [cmake args...] [--target TARGET...]
# release  -> build/release (Release, warnings as errors)
# sanitize -> build/sanitize (Debug, line tables only, with ASan + UBSan, warnings as errors)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
kind="${1:-release}"
shift || true
case "$kind" in
  release) dir="$here/build/release"; args=(-DCMAKE_BUILD_TYPE=Release) ;;
  # -g1: line tables are all a sanitizer report needs; full debug info costs a tenth of the build.
  sanitize) dir="$here/build/sanitize"; args=(-DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-g1 -DDAMPRIG_SANITIZE=ON -DDAMPRIG_BUILD_BENCH=OFF) ;;
  *) echo "usage: scripts/build.sh [release|sanitize]" >&2; exit 2 ;;
esac
targets=()
while [ $# -gt 0 ]; do
  if [ "$1" = --target ]; then shift; targets=("$@"); break; fi
  args+=("$1")
  shift
done
jobs="${DAMPRIG_JOBS:-$(nproc)}"
cmake -S "$here" -B "$dir" -G Ninja -DDAMPRIG_WERROR=ON "${args[@]}" >/dev/null
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build "$dir" -j "$jobs" --target "${targets[@]}"
else
  cmake --build "$dir" -j "$jobs"
fi
