#!/usr/bin/env bash
# Whole-process speed and peak memory of `damprig analyze` against a minimal scipy pipeline
# (bench/analysis_peer.py) on the same HDF5 files, in one run, one after the other:
#   * a 20 s trial (middle 10 s), damprig and scipy, one core each;
#   * a 1 h record (middle 3590 s: the exact 18,380,800-point spectrum has the prime factor
#     359 on both sides), damprig at --threads 1 and 2, scipy on one core;
#   * the demo's 20-trial campaign (2 s trials, middle 1 s), damprig at --threads 1 and 2.
# damprig runs the published procedure only (--set envelope.enabled=false), which is what the
# peer computes; one line per record also times the envelope spectrum on top of it.
# Each line is the median of REPEATS runs (default 3) of wall time and of peak RSS
# (/usr/bin/time). Also runs the in-memory kernel benchmark (bench/analysis_bench.cpp).
# Usage: bench/analysis_bench.sh [BUILD_DIR] [REPEATS]   (default build/release, 3)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$here/build/release}"
repeats="${2:-3}"
damprig="$build/apps/damprig"
[ -x "$damprig" ] || { echo "missing $damprig: build first" >&2; exit 1; }
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
py=/usr/bin/python3
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# median WALL_S PEAK_MB of `repeats` runs of the command.
measure() {
  local label="$1"
  shift
  local walls=() mems=()
  for _ in $(seq "$repeats"); do
    /usr/bin/time -f "%e %M" -o "$work/time" "$@" >/dev/null 2>"$work/err" ||
      { cat "$work/err" >&2; exit 1; }
    read -r w m <"$work/time"
    walls+=("$w")
    mems+=("$m")
  done
  local mw mm
  mw=$(printf '%s\n' "${walls[@]}" | sort -g | sed -n "$(((repeats + 1) / 2))p")
  mm=$(printf '%s\n' "${mems[@]}" | sort -g | sed -n "$(((repeats + 1) / 2))p")
  printf '%-44s median %8.3f s  peak %7.0f MB  (runs: %s s)\n' "$label" "$mw" \
    "$(awk -v k="$mm" 'BEGIN { print k / 1024 }')" "${walls[*]}"
}

echo "== files"
"$damprig" -q generate -o "$work/trial.h5" --duration 20 --rpm 600 --teeth 31
"$damprig" -q generate -o "$work/hour.h5" --duration 3600 --rpm 600 --teeth 31
(cd "$here" && "$damprig" -q record --campaign configs/campaigns/rig_chung.toml -o "$work/campaign" \
  --unattended >/dev/null)
ls -l "$work/trial.h5" "$work/hour.h5"

echo "== 20 s trial, middle 10 s, one core"
noenv=(--set envelope.enabled=false)
measure "damprig analyze --threads 1" taskset -c 0 "$damprig" -q analyze "$work/trial.h5" "${noenv[@]}" --threads 1
measure "damprig analyze --threads 1, envelope on" taskset -c 0 "$damprig" -q analyze "$work/trial.h5" --threads 1
measure "scipy peer" taskset -c 0 "$py" "$here/bench/analysis_peer.py" "$work/trial.h5" 10

echo "== 1 h record, middle 3590 s"
hour=(--set segment.duration_s=3590 "${noenv[@]}")
measure "damprig analyze --threads 1 (one core)" taskset -c 0 "$damprig" -q analyze "$work/hour.h5" "${hour[@]}" --threads 1
measure "damprig analyze --threads 2" "$damprig" -q analyze "$work/hour.h5" "${hour[@]}" --threads 2
measure "damprig analyze --threads 1, envelope on" taskset -c 0 "$damprig" -q analyze "$work/hour.h5" --set segment.duration_s=3590 --threads 1
measure "scipy peer (one core)" taskset -c 0 "$py" "$here/bench/analysis_peer.py" "$work/hour.h5" 3590
"$damprig" --json analyze "$work/hour.h5" "${hour[@]}" | "$py" -c \
  'import json,sys; print("damprig radial rms %.12g" % json.load(sys.stdin)["recordings"][0]["radial_rms"])'
"$py" "$here/bench/analysis_peer.py" "$work/hour.h5" 3590

echo "== the demo's 20-trial campaign (2 s trials, middle 1 s)"
camp=(--set segment.duration_s=1.0 --set welch.nperseg=2048 --set welch.noverlap=1024 "${noenv[@]}")
measure "damprig analyze --threads 1" "$damprig" -q analyze "$work/campaign/campaign.json" "${camp[@]}" --threads 1
measure "damprig analyze --threads 2" "$damprig" -q analyze "$work/campaign/campaign.json" "${camp[@]}" --threads 2

if [ -x "$build/bench/analysis_bench" ]; then
  echo "== kernels in memory (bench/analysis_bench.cpp, 20 s trial, n = 21)"
  taskset -c 0 "$build/bench/analysis_bench" 20 10 segment 21
fi
