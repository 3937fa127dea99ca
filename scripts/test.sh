#!/usr/bin/env bash
# Installs what is missing, builds, and runs the CTest suite; non-zero on any failure.
# Usage: scripts/test.sh                      release build, every test
#        scripts/test.sh --sanitize           ASan + UBSan build, every test but the slow,
#                                             browser and MPI ones
#        scripts/test.sh --sanitize SUITE...  the same for the named suites only (tests/ folder
#                                             names: common acquisition analysis report gear
#                                             damper scene calibration validation apps); only
#                                             what they need is built
# The full output goes to build/<kind>/test.log; a terminal sees the build's progress lines.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
kind=release
ctest_args=()
targets=()
if [ "${1:-}" = "--sanitize" ]; then
  kind=sanitize
  shift
  # Slow-labelled runs (whole calibration searches, the known-truth chain, the hour-long report),
  # the browser and the MPI runs grow 10-20x under ASan (and the latter
  # two test other programs too); they run in the release build.
  ctest_args+=(-LE "slow|browser|mpi")
  if [ $# -gt 0 ]; then
    labels=""
    for suite in "$@"; do
      if [ ! -f "$here/tests/$suite/CMakeLists.txt" ]; then
        echo "scripts/test.sh: no test suite '$suite' (a folder of tests/)" >&2
        exit 2
      fi
      labels="${labels:+$labels|}$suite"
      # Executables are damprig_<suite>_tests, except the CLI's (damprig_cli_tests).
      if [ "$suite" = apps ]; then targets+=(damprig damprig_cli_tests); else targets+=("damprig_${suite}_tests"); fi
    done
    ctest_args+=(-L "^($labels)\$")
  fi
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
fi
mkdir -p "$here/build/$kind"
log="$here/build/$kind/test.log"
echo "damprig: building $kind (${targets[*]:-everything}); full output in $log" >&2
build_args=()
if [ ${#targets[@]} -gt 0 ]; then build_args=(--target "${targets[@]}"); fi
if ! "$here/scripts/build.sh" "$kind" "${build_args[@]}" > >(tee "$log" | grep --line-buffered -E '^\[[0-9]+/[0-9]+\]|error|FAILED' >&2); then
  echo "damprig: the $kind build failed; see $log" >&2
  exit 1
fi
cd "$here/build/$kind"
ctest --output-on-failure -j "${DAMPRIG_JOBS:-$(nproc)}" "${ctest_args[@]}" 2>&1 | tee -a "$log"
exit "${PIPESTATUS[0]}"
