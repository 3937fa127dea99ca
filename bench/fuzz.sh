#!/usr/bin/env bash
# Fuzzes the ACC1 frame decoder and the CSV and WAV readers with libFuzzer for a bounded
# time each and prints executions and findings. Usage: bench/fuzz.sh [seconds per target]
# Needs clang and libclang-rt-14-dev (scripts/setup-bench.sh installs them).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
secs="${1:-60}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$here/scripts/setup-bench.sh"
gen="$here/build/release/common/generated"
[ -d "$gen" ] || "$here/scripts/build.sh" release >/dev/null
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -I"$here/acquisition/include"
       -I"$here/common/include" -I"$gen" -I/usr/include/hdf5/serial)
libs=(-L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5_hl -lhdf5 -lsndfile -lz -lfmt -ltomlplusplus -lpthread)
srcs=("$here"/acquisition/src/*.cpp "$here"/common/src/*.cpp)
clang++ "${flags[@]}" "$here/bench/fuzz/fuzz_sensor_frame.cpp" "$here/acquisition/src/sensor_frame.cpp" -lz -o "$out/frame"
clang++ "${flags[@]}" "$here/bench/fuzz/fuzz_recording_file.cpp" "${srcs[@]}" "${libs[@]}" -o "$out/file"
# Seeds: one valid input of each kind.
mkdir -p "$out/c_frame" "$out/c_csv" "$out/c_wav"
"$here/build/release/apps/damprig" generate -o "$out/seed.csv" --duration 0.05 >/dev/null
"$here/build/release/apps/damprig" generate -o "$out/seed.wav" --duration 0.05 >/dev/null
cp "$out/seed.csv" "$out/c_csv/"
cp "$out/seed.wav" "$out/c_wav/"
run() {  # name, binary, corpus, env
  local name=$1 bin=$2 corpus=$3
  shift 3
  local log="$out/$name.log"
  env "$@" "$bin" -max_total_time="$secs" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 "$corpus" >"$log" 2>&1 || true
  local execs crashes
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
  [ "$execs" = "?" ] && execs=$(grep -oE '#[0-9]+' "$log" | tail -1 | tr -d '#')
  crashes=$(grep -cE 'ERROR: (libFuzzer|AddressSanitizer|UndefinedBehaviorSanitizer)|runtime error' "$log" || true)
  printf '%-12s %8ss  executions %-10s findings %s\n' "$name" "$secs" "$execs" "$crashes"
  if [ "$crashes" != "0" ]; then grep -m5 -E 'ERROR|runtime error' "$log"; fi
}
run frame "$out/frame" "$out/c_frame"
run csv "$out/file" "$out/c_csv" FUZZ_EXT=csv
run wav "$out/file" "$out/c_wav" FUZZ_EXT=wav
