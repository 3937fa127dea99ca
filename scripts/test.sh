#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole CTest suite; non-zero on any failure.
# Usage: scripts/test.sh            release build, every test
#        scripts/test.sh --sanitize ASan + UBSan build, every test but the slow, browser and MPI ones
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
kind=release
ctest_args=()
if [ "${1:-}" = "--sanitize" ]; then
  kind=sanitize
  # Slow-labelled runs (whole calibration searches, the known-truth chain, the hour-long report),
  # the browser and the MPI runs grow 10-20x under ASan (and the latter
  # two test other programs too); they run in the release build.
  ctest_args+=(-LE "slow|browser|mpi")
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
fi
"$here/scripts/build.sh" "$kind"
cd "$here/build/$kind"
ctest --output-on-failure -j "${DAMPRIG_JOBS:-$(nproc)}" "${ctest_args[@]}"
