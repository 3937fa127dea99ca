#!/usr/bin/env bash
# Fuzzes the ACC1 frame decoder, the CSV and WAV readers and the JSON sidecar parser with
# libFuzzer (+ ASan + UBSan) for a bounded time each, one after the other, and prints per
# target: executions, exec/s, corpus size, coverage (cov = edges, ft = features), peak RSS
# and findings. A finding's input is kept in <work>/artifacts.
#
# Usage: bench/fuzz.sh [seconds per target] [work dir] [targets]
#   seconds   default 60
#   work dir  binaries, corpora and artifacts; default a temporary folder removed at exit
#   targets   comma-separated subset of frame,csv,wav,sidecar; default all
# Limits: -rss_limit_mb=512 -malloc_limit_mb=256 (an input needing more is a finding:
# the readers must not allocate beyond what the input implies), -timeout=10 s per input.
# Needs clang and libclang-rt-14-dev (scripts/setup-bench.sh installs them) and a release
# build (build/release, for the generated version header and `damprig generate` seeds).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
secs="${1:-60}"
targets=",${3:-frame,csv,wav,sidecar},"
if [ -n "${2:-}" ]; then
  out="$(mkdir -p "$2" && cd "$2" && pwd)"
else
  out="$(mktemp -d)"
  trap 'rm -rf "$out"' EXIT
fi
"$here/scripts/setup-bench.sh"
gen="$here/build/release/common/generated"
cli="$here/build/release/apps/damprig"
[ -d "$gen" ] && [ -x "$cli" ] || "$here/scripts/build.sh" release >/dev/null
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$here/acquisition/include" -I"$here/common/include" -I"$gen" -I/usr/include/hdf5/serial)
libs=(-L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5_hl -lhdf5 -lsndfile -lasound -lz -lfmt -ltomlplusplus -lpthread)
srcs=("$here"/acquisition/src/*.cpp "$here"/common/src/*.cpp)
mkdir -p "$out/bin" "$out/artifacts"
stale() {  # binary, sources...: true if the binary is missing or older than a source or header
  local bin=$1
  shift
  [ -x "$bin" ] || return 0
  [ -n "$(find "$@" "$here/acquisition/include" "$here/common/include" -newer "$bin" -print -quit)" ]
}
if stale "$out/bin/frame" "$here/bench/fuzz/fuzz_sensor_frame.cpp" "$here/acquisition/src/sensor_frame.cpp"; then
  echo "building the frame harness in $out/bin" >&2
  clang++ "${flags[@]}" "$here/bench/fuzz/fuzz_sensor_frame.cpp" "$here/acquisition/src/sensor_frame.cpp" -lz -o "$out/bin/frame"
fi
if stale "$out/bin/file" "$here/bench/fuzz/fuzz_recording_file.cpp" "${srcs[@]}" "$here/acquisition/src"; then
  echo "building the file harness in $out/bin" >&2
  clang++ "${flags[@]}" "$here/bench/fuzz/fuzz_recording_file.cpp" "${srcs[@]}" "${libs[@]}" -o "$out/bin/file"
fi

# Seeds: valid inputs of each kind (kept if the corpus folder already has them).
mkdir -p "$out/c_frame" "$out/c_csv" "$out/c_wav" "$out/c_sidecar"
python3 - "$out/c_frame" <<'PY'
import struct, sys, zlib
def frame(typ, payload, n_frames=0, n_ch=0, fmt=4, seq=0, first=0):
    h = struct.pack("<IBBHIIQqIHBBIH2x", 0x31434341, 1, typ, 48, 7, seq, first, 123456789,
                    5120000, n_frames, n_ch, fmt, 1, 0)
    body = h + payload
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)
seeds = {
    "f32": frame(1, struct.pack("<6f", 0.5, -1, 2, 0, 1e-3, 9.81), 2, 3, 4),
    "i16": frame(1, struct.pack("<6h", 1, -2, 3, 32767, -32768, 0), 2, 3, 1, 1, 2),
    "i24": frame(1, bytes([1, 0, 0, 0xFF, 0xFF, 0xFF, 0, 0, 0x80]), 1, 3, 2, 2, 4),
    "i32": frame(1, struct.pack("<3i", 1, -1, 2**31 - 1), 1, 3, 3, 3, 5),
    "desc": frame(2, b'{"channels":[{"name":"x","scale":0.001,"unit":"m/s^2"}]}'),
    "end": frame(4, b"", first=100),
}
for k, v in seeds.items():
    open(f"{sys.argv[1]}/{k}", "wb").write(v)
PY
"$cli" --quiet generate -o "$out/seed.csv" --duration 0.02 >/dev/null
"$cli" --quiet generate -o "$out/seed.wav" --duration 0.02 >/dev/null
"$cli" --quiet generate -o "$out/seed16.wav" --duration 0.02 --pcm pcm16 >/dev/null
"$cli" --quiet generate -o "$out/seed24.wav" --duration 0.02 --pcm pcm24 >/dev/null
cp "$out/seed.csv" "$out/c_csv/"
cp "$out/seed.wav" "$out/seed16.wav" "$out/seed24.wav" "$out/c_wav/"
cp "$out/seed.csv.json" "$out/seed16.wav.json" "$out/c_sidecar/"
printf '%% Sample Rate: 100 Hz\r\nX (m/s^2);Y [g];Z\r\n1,5;2,0;-3\r\n4;5;6\r\n' >"$out/c_csv/daq_semicolon.csv"
printf '# sample_rate_hz = 5120\ntime\tacc x\tacc y\n0\t1\t2\n0.0001953125\t3\t4\n' >"$out/c_csv/daq_tab.csv"
printf '\xEF\xBB\xBF1 2 3\n4 5 6\n' >"$out/c_csv/bom_space.csv"

printf '%-8s %6s %12s %9s %8s %6s %6s %8s %s\n' target secs executions exec/s corpus cov ft rss_mb findings
run() {  # name, binary, corpus, env...
  local name=$1 bin=$2 corpus=$3
  shift 3
  local log="$out/$name.log"
  local start=$(ls "$corpus" | wc -l)
  (cd "$out" && env "$@" "$bin" -max_total_time="$secs" -rss_limit_mb=512 -malloc_limit_mb=256 \
    -timeout=10 -max_len=65536 -print_final_stats=1 -artifact_prefix="$out/artifacts/$name-" \
    "$corpus" >"$log" 2>&1) || true
  local execs eps rss done_line cov ft corp crashes
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
  eps=$(grep -oE 'stat::average_exec_per_sec: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
  rss=$(grep -oE 'stat::peak_rss_mb: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "?")
  done_line=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' <<<"$done_line" | grep -oE '[0-9]+' || echo "?")
  ft=$(grep -oE 'ft: [0-9]+' <<<"$done_line" | grep -oE '[0-9]+' || echo "?")
  corp=$(grep -oE 'corp: [0-9]+/[0-9]+[a-zA-Z]*' <<<"$done_line" | cut -d' ' -f2 || echo "?")
  crashes=$(grep -cE '^==[0-9]+== ?ERROR|ERROR: libFuzzer|runtime error|SUMMARY: (Address|Undefined)' "$log" || true)
  printf '%-8s %6s %12s %9s %8s %6s %6s %8s %s (seeds %s)\n' "$name" "$secs" "$execs" "$eps" "$corp" \
    "$cov" "$ft" "$rss" "$crashes" "$start"
  if [ "$crashes" != "0" ]; then grep -m8 -E 'ERROR|runtime error|SUMMARY|Test unit written' "$log"; fi
}
want() { [[ "$targets" == *",$1,"* ]]; }
want frame && run frame "$out/bin/frame" "$out/c_frame"
want csv && run csv "$out/bin/file" "$out/c_csv" FUZZ_EXT=csv
want wav && run wav "$out/bin/file" "$out/c_wav" FUZZ_EXT=wav
want sidecar && run sidecar "$out/bin/file" "$out/c_sidecar" FUZZ_EXT=sidecar
exit 0
