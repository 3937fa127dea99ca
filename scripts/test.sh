#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole CTest suite; non-zero on any failure.
# Usage: scripts/test.sh            release build, every test
#        scripts/test.sh --sanitize ASan + UBSan build, every test not tagged [slow]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
kind=release
ctest_args=()
if [ "${1:-}" = "--sanitize" ]; then
  kind=sanitize
  # [slow] cases are physics sweeps whose cost grows 10-20x under ASan; they run in release.
  ctest_args+=(-LE slow)
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
fi
"$here/scripts/build.sh" "$kind"
cd "$here/build/$kind"
ctest --output-on-failure -j "${DAMPRIG_JOBS:-$(nproc)}" "${ctest_args[@]}"
