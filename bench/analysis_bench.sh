#!/usr/bin/env bash
# Runs the damprig analysis benchmark and its scipy peer back to back; builds nothing.
# Usage: bench/analysis_bench.sh [BUILD_DIR]   (default build/release)
# Both sides are pinned to one core (taskset -c 0; the damprig procedure is single-threaded,
# numpy/BLAS threads are set to 1).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build/release}"
bin="$build/bench/analysis_bench"
[ -x "$bin" ] || { echo "missing $bin: build the analysis_bench target first" >&2; exit 1; }
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
py=/usr/bin/python3
echo "== 20 s trial (middle 10 s) =="
taskset -c 0 "$bin" 20 10 segment 21
taskset -c 0 "$py" "$here/bench/analysis_bench.py" 20 10 21
echo "== 1 h record (middle 3590 s) =="
taskset -c 0 "$bin" 3600 3590 fast 3
taskset -c 0 "$bin" 3600 3590 segment 3
taskset -c 0 "$py" "$here/bench/analysis_bench.py" 3600 3590 3
echo "== 1 h record, peak memory of one fresh run =="
taskset -c 0 "$bin" 3600 3590 fast 1 cold
