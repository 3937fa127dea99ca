#!/usr/bin/env bash
# Fuzzes damprig's input-facing code with libFuzzer (+ ASan + UBSan) for a bounded time per
# target, one target after the other, each a single process, and prints per target:
# executions, exec/s, corpus size, coverage (cov = edges, ft = features), peak RSS, findings
# in damprig's code and crashes inside the libraries it calls.
#
# Targets (harnesses in bench/fuzz/):
#   frame    ACC1 frame decoder
#   csv      CSV reader            (read_recording on a .csv)
#   wav      WAV reader            (read_recording on a .wav, through libsndfile)
#   sidecar  JSON sidecar parser   (beside a fixed valid CSV)
#   hdf5     HDF5 reader           (read_recording + read_block_table on a .h5; structure-aware
#                                   mutator: HDF5 signature kept, metadata checksums rewritten)
#   recover  recover_recording     (same mutator, half of the mutations truncating; the output
#                                   must read back)
#   mat      MAT reader            (read_recording on a .mat, v5 and v7.3, through libmatio)
#   uff      UFF dataset 58 parser (parse_uff + uff_recording on the bytes, with uff.dict)
#
# Usage: bench/fuzz.sh [seconds per target] [work dir] [targets]
#   seconds   default 60
#   work dir  binaries, corpora, logs and artifacts; default a temporary folder removed at exit
#   targets   comma-separated subset of the names above; default all
# Each target stops after `seconds` or 1 000 000 executions, whichever comes first.
# Limits: -rss_limit_mb=512, -timeout=10 s per input, and 256 MB per allocation: damprig's own
# allocations over that are findings (the readers must not allocate beyond what the input
# implies), a library's are library crashes (see asan_base below).
#
# A crash stops libFuzzer; the script runs the input again alone (full allocation stacks),
# classifies it by its stack and restarts the target on its corpus for the time left (the
# executions that re-run the corpus are counted and shown). A crash whose frames, below the
# first frame in damprig's code, are all inside libhdf5 or libmatio (damprig called H5*/Mat_*
# and the library failed inside) is a library crash: its input goes to <work>/library/ with
# its stack in a .txt beside it, and it is not counted as a finding. Anything else (a frame of
# damprig's code on top, a harness check, an exception other than damprig::Error, a slow input
# or an allocation over the limit made by damprig) is a finding; its input stays in
# <work>/artifacts. An input that does not crash again alone is classified by the stack of the
# fuzzing run and marked so. The HDF5 and MAT targets fuzz without leak checks (libhdf5 leaks
# on many of its error paths) and get one leak pass over their final corpus instead.
#
# Needs clang and libclang-rt-14-dev (scripts/setup-bench.sh installs them), a release build
# (build/release, for the generated version header and `damprig generate` seeds), and for the
# foreign-file seeds Debian's python3 with h5py and scipy (seeds are skipped without them).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
secs="${1:-60}"
all_targets=frame,csv,wav,sidecar,hdf5,recover,mat,uff
targets=",${3:-$all_targets},"
max_runs=1000000
if [ -n "${2:-}" ]; then
  out="$(mkdir -p "$2" && cd "$2" && pwd)"
else
  out="$(mktemp -d)"
  trap 'rm -rf "$out"' EXIT
fi
want() { [[ "$targets" == *",$1,"* ]]; }
"$here/scripts/setup-bench.sh"
gen="$here/build/release/common/generated"
cli="$here/build/release/apps/damprig"
[ -d "$gen" ] && [ -x "$cli" ] || "$here/scripts/build.sh" release >/dev/null
py=/usr/bin/python3  # Debian's, with h5py and scipy for the foreign-file seeds
# An allocation over 256 MB (the -malloc_limit_mb limit) is reported where it is asked for,
# with its stack, before ASan maps (and poisons the shadow of) gigabytes for it: damprig's is
# a finding, a library's a library crash. Not a NULL return: libhdf5 1.10 then collects its
# free lists, which corrupts them, and later inputs crash where none of them is the cause.
# The quarantine that catches a use after free is 64 MB instead of 256 MB, so that
# -rss_limit_mb measures the readers.
asan_base="max_allocation_size_mb=256:quarantine_size_mb=64"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

# ---- build ----
common=(-std=c++20 -O1 -g -fno-sanitize-recover=undefined
        -I"$here/acquisition/include" -I"$here/common/include" -I"$gen" -I/usr/include/hdf5/serial)
libs=(-L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5_hl -lhdf5 $(pkg-config --libs matio)
      -lsndfile -lasound -lz -lfmt -ltomlplusplus -lpthread)
srcs=("$here"/acquisition/src/*.cpp "$here"/common/src/*.cpp)
headers=("$here/acquisition/include" "$here/common/include" "$here"/acquisition/src/*.hpp "$gen")
mkdir -p "$out/bin" "$out/obj" "$out/artifacts" "$out/library" "$out/tmp"
# The harnesses' folders (one per fuzzer process) stay in the work dir, and go after each target.
export TMPDIR="$out/tmp"
stale() {  # target file, inputs...: true if the target is missing or older than an input
  local target=$1
  shift
  [ -e "$target" ] || return 0
  [ -n "$(find "$@" -newer "$target" -print -quit)" ]
}
# The libraries' sources once, as objects with coverage (fuzzer-no-link), for every harness.
# clang 14 does not yet let a lambda capture a structured binding (C++20; clang 16 does, GCC
# builds the tree): a source it refuses for that alone is compiled from a copy whose
# `for (const auto& [a, b] : m) {` lines bind a and b as references instead, on the same line
# (#line keeps the original file and line numbers in the debug info and in stacks).
# An object is rebuilt when its source or a header it includes (from clang's -MMD list) is
# newer; without a list, when any of the tree's headers is.
objs=()
deps_of() {  # object: the files its dependency list names, else the tree's headers
  local d="${1%.o}.d"
  if [ -s "$d" ]; then
    sed -e 's/^[^:]*://' -e 's/\\$//' "$d" | tr -s ' ' '\n' | grep -v '^$'
  else
    printf '%s\n' "${headers[@]}"
  fi
}
build_objects() {
  local s o err
  for s in "${srcs[@]}"; do
    o="$out/obj/$(basename "$(dirname "$(dirname "$s")")")_$(basename "${s%.cpp}").o"
    objs+=("$o")
    if mapfile -t deps < <(deps_of "$o") && stale "$o" "$s" "${deps[@]}"; then
      echo "compiling $(basename "$s")" >&2
      err="$out/obj/$(basename "$o" .o).err"
      rm -f "${o%.o}.d"
      if ! clang++ "${common[@]}" -MMD -MF "${o%.o}.d" -fsanitize=fuzzer-no-link,address,undefined \
          -c "$s" -o "$o" 2>"$err"; then
        if grep -q "reference to local binding" "$err"; then
          echo "  (clang 14: structured binding captured by a lambda; compiling a copy that binds references)" >&2
          { printf '#line 1 "%s"\n' "$s"
            sed -E 's/for \(const auto& \[([A-Za-z_]+), ([A-Za-z_]+)\] : ([A-Za-z_.]+)\) \{/for (const auto\& \1_\2_entry : \3) { const auto\& \1 = \1_\2_entry.first; const auto\& \2 = \1_\2_entry.second;/' "$s"
          } >"$out/obj/$(basename "$s")"
          clang++ "${common[@]}" -I"$(dirname "$s")" -MMD -MF "${o%.o}.d" \
            -fsanitize=fuzzer-no-link,address,undefined -c "$out/obj/$(basename "$s")" -o "$o"
        else
          cat "$err" >&2
          return 1
        fi
      fi
    fi
  done
}
harness() {  # name, harness source
  local bin="$out/bin/$1" src="$here/bench/fuzz/$2"
  if stale "$bin" "$src" "$here"/bench/fuzz/*.hpp "${objs[@]}"; then
    echo "linking the $1 harness in $out/bin" >&2
    clang++ "${common[@]}" -fsanitize=fuzzer,address,undefined "$src" "${objs[@]}" "${libs[@]}" \
      -o "$bin"
  fi
}
if want frame && stale "$out/bin/frame" "$here/bench/fuzz/fuzz_sensor_frame.cpp" \
    "$here/acquisition/src/sensor_frame.cpp" "${headers[@]}"; then
  echo "building the frame harness in $out/bin" >&2
  clang++ "${common[@]}" -fsanitize=fuzzer,address,undefined "$here/bench/fuzz/fuzz_sensor_frame.cpp" \
    "$here/acquisition/src/sensor_frame.cpp" -lz -o "$out/bin/frame"
fi
if want csv || want wav || want sidecar || want hdf5 || want recover || want mat || want uff; then
  build_objects
fi
if want csv || want wav || want sidecar; then harness file fuzz_recording_file.cpp; fi
want hdf5 && harness hdf5 fuzz_hdf5.cpp
want recover && harness recover fuzz_recover.cpp
want mat && harness mat fuzz_mat.cpp
want uff && harness uff fuzz_uff.cpp

# ---- seeds: valid inputs of each kind (kept if the corpus folder already has them) ----
mkdir -p "$out/c_frame" "$out/c_csv" "$out/c_wav" "$out/c_sidecar" "$out/c_hdf5" "$out/c_recover" \
  "$out/c_mat" "$out/c_uff" "$out/seeds"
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
s="$out/seeds"
"$cli" --quiet generate -f -o "$s/seed.csv" --duration 0.02 >/dev/null
"$cli" --quiet generate -f -o "$s/seed.wav" --duration 0.02 >/dev/null
"$cli" --quiet generate -f -o "$s/seed16.wav" --duration 0.02 --pcm pcm16 >/dev/null
"$cli" --quiet generate -f -o "$s/seed24.wav" --duration 0.02 --pcm pcm24 >/dev/null
cp "$s/seed.csv" "$out/c_csv/"
cp "$s/seed.wav" "$s/seed16.wav" "$s/seed24.wav" "$out/c_wav/"
cp "$s/seed.csv.json" "$s/seed16.wav.json" "$out/c_sidecar/"
printf '%% Sample Rate: 100 Hz\r\nX (m/s^2);Y [g];Z\r\n1,5;2,0;-3\r\n4;5;6\r\n' >"$out/c_csv/daq_semicolon.csv"
printf '# sample_rate_hz = 5120\ntime\tacc x\tacc y\n0\t1\t2\n0.0001953125\t3\t4\n' >"$out/c_csv/daq_tab.csv"
printf '\xEF\xBB\xBF1 2 3\n4 5 6\n' >"$out/c_csv/bom_space.csv"
if want hdf5 || want recover || want mat; then
  # damprig's own: a closed recording, its float64 copy, and one whose writer was killed
  # (SWMR flags set, read up to its last commit).
  "$cli" --quiet generate -f -o "$s/seed.h5" --duration 0.05 >/dev/null
  "$cli" --quiet convert -f "$s/seed.h5" "$s/s64.h5" --sample-type float64 >/dev/null
  if [ ! -s "$s/crash.h5" ]; then
    (timeout -s KILL 1.5 "$cli" --quiet record 'siggen://?rpm=600&paced=1' -o "$s/crash.h5" -f \
      --duration 10 >/dev/null 2>&1 || true) 2>/dev/null
  fi
  "$cli" --quiet convert -f "$s/seed.h5" "$s/s5.mat" --mat-version 5 >/dev/null
  "$cli" --quiet convert -f "$s/seed.h5" "$s/s73.mat" --mat-version 7.3 >/dev/null
  cp "$s/seed.h5" "$s/s64.h5" "$s/crash.h5" "$out/c_hdf5/"
  cp "$s/seed.h5" "$s/s64.h5" "$s/crash.h5" "$out/c_recover/"
  cp "$s/s5.mat" "$s/s73.mat" "$out/c_mat/"
  # Other programs' files: h5py datasets in either orientation with the usual rate attributes,
  # scipy.io.savemat matrices and vectors with a rate scalar.
  "$py" - "$out/c_hdf5" "$out/c_mat" <<'PY' || echo "h5py/scipy seeds skipped (no h5py or scipy for $py)" >&2
import sys
import numpy as np
h5dir, matdir = sys.argv[1], sys.argv[2]
rng = np.random.default_rng(1)
n = 64
try:
    import h5py
    with h5py.File(f"{h5dir}/h5py_nx3_fs.h5", "w") as f:
        d = f.create_dataset("accel", data=rng.standard_normal((n, 3)).astype("f4"))
        d.attrs["fs"] = 5120.0
    with h5py.File(f"{h5dir}/h5py_3xn_columns.h5", "w") as f:
        d = f.create_dataset("data", data=rng.standard_normal((3, n)))
        d.attrs["columns"] = ["ax", "ay", "az"]
        d.attrs["unit"] = "g"
        f.attrs["sample_rate"] = 2048
    with h5py.File(f"{h5dir}/h5py_vector_time.h5", "w") as f:
        g = f.create_group("run1")
        g.create_dataset("signal", data=rng.standard_normal(n))
        g.create_dataset("time", data=np.arange(n) / 1000.0)
    with h5py.File(f"{h5dir}/h5py_int16_gzip_dt.h5", "w") as f:
        d = f.create_dataset("counts", data=(rng.standard_normal((n, 2)) * 1000).astype("i2"),
                             chunks=(16, 2), compression="gzip")
        d.attrs["dt"] = 1.0 / 4096
except ImportError:
    print("h5py seeds skipped", file=sys.stderr)
try:
    from scipy.io import savemat
    savemat(f"{matdir}/scipy_samples_fs.mat", {"samples": rng.standard_normal((n, 3)), "fs": 5120.0})
    savemat(f"{matdir}/scipy_3xn_single_dt.mat",
            {"data": rng.standard_normal((3, n)).astype("f4"), "dt": 1.0 / 2048})
    savemat(f"{matdir}/scipy_vectors_t.mat",
            {"x": rng.standard_normal(n), "y": rng.standard_normal(n), "t": np.arange(n) / 1000.0})
    savemat(f"{matdir}/scipy_compressed.mat",
            {"acc": (rng.standard_normal((n, 2)) * 100).astype("i2"), "Fs": 1000},
            do_compression=True)
except ImportError:
    print("scipy seeds skipped", file=sys.stderr)
PY
fi
if want uff; then
  # Dataset 58 as tests/acquisition/uff_test.cpp writes it: ASCII time histories (single,
  # double, uneven), a complex FRF, 58b little and big endian, and the 151/164/2411 datasets a
  # Test.Lab export carries besides.
  python3 - "$out/c_uff" <<'PY'
import math, struct, sys
d = sys.argv[1]
def header(n, typ=1, node=1, direction=1, ordinate=2, even=True, dx=1.0 / 5120, x0=0.0,
           unit="g", eol="\n"):
    s = "Point%d accel%s NONE%s 06-Mar-15 10:23:45%sNONE%sNONE%s" % (node, eol, eol, eol, eol, eol)
    s += "%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d" % (typ, 1, 0, 0, "NONE", node, direction,
                                                      "NONE", 0, 0) + eol
    s += "%10d%10d%10d%13.5E%13.5E%13.5E" % (ordinate, n, 1 if even else 0, x0 if even else 0.0,
                                             dx if even else 0.0, 0.0) + eol
    axis = lambda t, label, u: "%10d%5d%5d%5d %-20s %-20s" % (t, 0, 0, 0, label, u) + eol
    return s + axis(17, "Time", "s") + axis(12, "Acceleration", unit) + axis(0, "NONE", "NONE") \
        + axis(0, "NONE", "NONE")
def values(n, c):
    return [(0.3 + 0.2 * c) * math.sin(2 * math.pi * 310 * i / 5120 + c) for i in range(n)]
def ascii58(n=32, node=1, direction=1, ordinate=2, typ=1, even=True, eol="\n"):
    s = "    -1" + eol + "    58" + eol + header(n, typ, node, direction, ordinate, even, eol=eol)
    flat = []
    for i, v in enumerate(values(n, abs(direction))):
        if not even:
            flat.append(i / 5120.0)
        flat.append(v)
        if ordinate in (5, 6):
            flat.append(-v / 2)
    if ordinate in (2, 5):
        fmt, per = "%13.5E", 6
        lines = [flat[k:k + per] for k in range(0, len(flat), per)]
        s += "".join("".join(fmt % x for x in l) + eol for l in lines)
    elif even:
        lines = [flat[k:k + 4] for k in range(0, len(flat), 4)]
        s += "".join("".join("%20.12E" % x for x in l) + eol for l in lines)
    else:
        lines = [flat[k:k + 4] for k in range(0, len(flat), 4)]
        s += "".join("".join(("%13.5E" if j % 2 == 0 else "%20.12E") % x for j, x in enumerate(l))
                     + eol for l in lines)
    return s + "    -1" + eol
def binary58(n=32, ordinate=2, big=False, direction=1, even=True):
    e = ">" if big else "<"
    data = b""
    for i, v in enumerate(values(n, direction)):
        if not even:
            data += struct.pack(e + "f", i / 5120.0)
        data += struct.pack(e + ("f" if ordinate in (2, 5) else "d"), v)
    s = "    -1\n" + "%6d%c%6d%6d%12d%12d%6d%6d%12d%12d" % (58, "b", 2 if big else 1, 2, 11,
                                                          len(data), 0, 0, 0, 0) + "\n"
    s += header(n, 1, 1, direction, ordinate, even)
    return s.encode() + data + b"    -1\n"
others = ("    -1\n   151\nproject\nmodel\nNONE\nNONE\nNONE\nNONE\n    -1\n"
          "    -1\n   164\n         1SI - mks (Newton)  2\n"
          "  1.00000000000000E+00  1.00000000000000E+00  1.00000000000000E+00\n"
          "  2.73150000000000E+02\n    -1\n")
nodes = ("    -1\n  2411\n         1         1         1        11\n"
         "   0.0000000000000000D+00   0.0000000000000000D+00   0.0000000000000000D+00\n"
         "        -1\n    -1\n")
files = {
    "rig3.uff": others + "".join(ascii58(32, 7, a) for a in (1, 2, -3)) + nodes,
    "double.uff": ascii58(24, 1, 1, ordinate=4),
    "uneven.uff": ascii58(16, 1, 2, ordinate=4, even=False),
    "frf.uff": ascii58(16, 1, 3, ordinate=5, typ=4),
    "crlf.unv": ascii58(12, 2, 1, eol="\r\n"),
}
for k, v in files.items():
    open(f"{d}/{k}", "w", newline="").write(v)
open(f"{d}/b_le_single.uff", "wb").write(binary58(32))
open(f"{d}/b_be_double.uff", "wb").write(binary58(24, ordinate=4, big=True, direction=2))
open(f"{d}/b_uneven.uff", "wb").write(binary58(16, ordinate=2, even=False))
PY
fi

# ---- runs ----
# Frame classes of an ASan/UBSan/libFuzzer stack line: H libhdf5, M libmatio, S libsndfile,
# D damprig's code and the harnesses (a source file of this tree), O anything else (the
# sanitizers, libFuzzer, the allocator, libc, libstdc++ and their inlined headers).
frame_class='
  function cls(line) {
    if (line ~ /libhdf5/) return "H"
    if (line ~ /libmatio/) return "M"
    if (line ~ /libsndfile/) return "S"
    if (index(line, here "/") > 0) return "D"
    return "O"
  }
  function fn(line,   f) {
    f = line; gsub(/\(anonymous namespace\)/, "{anon}", f)
    if (f !~ / in /) { sub(/^[^(]*\(/, "", f); sub(/\).*$/, "", f); sub(/^.*\//, "", f); return f }
    sub(/^ *#[0-9]+ 0x[0-9a-f]+ in /, "", f); sub(/ *\(.*$/, "", f); sub(/^.* /, "", f)
    return f
  }'
# Prints "library|<summary>" or "damprig|<summary>" for the first report in a log: library
# when the first frame that is not O (from the top of the stack) is a library's, damprig when
# it is damprig's.
classify() {
  awk -v here="$here" "$frame_class"'
    !started && (/^==[0-9]+== ?ERROR/ || /runtime error:/ || /==recover-harness==/ || /deadly signal/) {
      started = 1; kind = $0
      sub(/^==[0-9]+== ?ERROR: /, "", kind); sub(/ on (unknown )?address.*$/, "", kind)
      sub(/^.*runtime error: /, "UBSan: ", kind); sub(/ \(pc .*$/, "", kind)
      sub(/^==recover-harness== /, "harness check: ", kind)
      sub(/: memory ranges .* overlap$/, "", kind); sub(/ \(used: [0-9]+Mb; limit: [0-9]+Mb\)/, "", kind)
      sub(/ on 0x[0-9a-f]+ in thread T0:?/, "", kind); gsub(/0x[0-9a-f]+/, "N", kind)
      sub(/ \(N after adjustments for alignment, red zones etc\.\)/, "", kind)
      next
    }
    started && /^ *#[0-9]+ 0x/ && !done {
      c = cls($0)
      if (c == "O") next
      if (c == "D") { caller = fn($0); done = 1; next }
      nlib++; lib[nlib] = fn($0)
    }
    END {
      if (!started) { print "damprig|no report in the log"; exit }
      s = kind ": "
      if (nlib > 0) {
        s = s lib[1]; for (i = 2; i <= nlib && i <= 3; i++) s = s " < " lib[i]
        if (nlib > 4) s = s " < ..."
        if (nlib > 3) s = s " < " lib[nlib]
        s = s (caller != "" ? " (called from " caller ")" : " (no damprig frame in the stack)")
        print "library|" s
      } else {
        print "damprig|" s (caller != "" ? "in " caller : "no frame of damprig or a library")
      }
    }' "$1"
}

printf '%-8s %6s %12s %9s %8s %6s %6s %8s %8s %s\n' target secs executions exec/s corpus cov ft \
  rss_mb findings library
library_report=()
leak_report=()
limits=(-rss_limit_mb=512 -malloc_limit_mb=256 -timeout=10)
# The crash's input once more, alone, with full stacks for the allocation (ASan records
# allocation stacks with the fast unwinder, which stops at the first library built without
# frame pointers); prints the log to classify.
reproduce() {  # binary, unit, log of the fuzzing run, leaks, env...
  local bin=$1 unit=$2 log=$3 leaks=$4
  shift 4
  (cd "$out" && env "$@" ASAN_OPTIONS="$asan_base:detect_leaks=$leaks:fast_unwind_on_malloc=0" \
    "$bin" "${limits[@]}" -runs=1 "$unit" >"$log.repro" 2>&1) || true
  if grep -qE '^==[0-9]+== ?ERROR|runtime error:|==recover-harness==|deadly signal' "$log.repro"; then
    echo "$log.repro"
  else
    echo "$log"
  fi
}
run() {  # name, binary, corpus, max_len, leaks (1: per input while fuzzing, 0: one pass after), extra libFuzzer flags (a string), env...
  local name=$1 bin=$2 corpus=$3 max_len=$4 leaks=$5 extra=$6
  shift 6
  local seeds=$(ls "$corpus" | wc -l)
  local t0=$SECONDS execs=0 reload=0 rss=0 own=0 lib=0 segment=0 cov="?" ft="?" corp="?" left
  while :; do
    left=$((secs - (SECONDS - t0)))
    [ "$left" -ge 5 ] && [ "$execs" -lt "$max_runs" ] && [ "$segment" -lt 200 ] || break
    segment=$((segment + 1))
    local log="$out/$name.$segment.log"
    # shellcheck disable=SC2086
    (cd "$out" && env "$@" ASAN_OPTIONS="$asan_base:detect_leaks=$leaks" "$bin" \
      -max_total_time="$left" -runs=$((max_runs - execs)) "${limits[@]}" -max_len="$max_len" \
      $extra -print_final_stats=1 -artifact_prefix="$out/artifacts/$name-" "$corpus" >"$log" 2>&1) || true
    local e r last
    e=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' | tail -1 || true)
    last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
    [ -n "$e" ] || e=$(grep -oE '^#[0-9]+' <<<"$last" | tr -d '#' || echo 0)
    execs=$((execs + ${e:-0}))
    reload=$((reload + $(grep -oE '^#[0-9]+[[:space:]]+INITED' "$log" | grep -oE '[0-9]+' || echo 0)))
    r=$(grep -oE 'stat::peak_rss_mb: *[0-9]+' "$log" | grep -oE '[0-9]+$' | tail -1 || true)
    [ -n "$r" ] || r=$(grep -oE 'rss: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo 0)
    [ "${r:-0}" -gt "$rss" ] && rss=$r
    if [ -n "$last" ]; then
      cov=$(grep -oE 'cov: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo "$cov")
      ft=$(grep -oE 'ft: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo "$ft")
      corp=$(grep -oE 'corp: [0-9]+/[0-9]+[a-zA-Z]*' <<<"$last" | cut -d' ' -f2 || echo "$corp")
    fi
    local unit
    unit=$(grep -oE 'Test unit written to [^ ]+' "$log" | tail -1 | sed 's/^Test unit written to //' || true)
    if ! grep -qE '^==[0-9]+== ?ERROR|runtime error:|==recover-harness==|deadly signal|Test unit written' "$log"; then
      break  # time or runs used up
    fi
    local verdict summary report="$log"
    [ -n "$unit" ] && [ -f "$unit" ] && report=$(reproduce "$bin" "$unit" "$log" "$leaks" "$@")
    IFS='|' read -r verdict summary < <(classify "$report")
    # An input that crashes only after others (libhdf5 reads outside its buffers without ASan
    # seeing it, so whether it faults depends on the heap) may have entered the corpus: out
    # with it, or every restart would stop on it while loading.
    [ -n "$unit" ] && rm -f "$corpus/$(basename "$unit" | sed 's/^.*-//')"
    # Not again when run alone (libhdf5 reading outside its buffers faults only with some heap
    # layouts; an RSS limit reached by what earlier inputs left allocated): classified by the
    # stack of the fuzzing run, and said so.
    [ "$report" = "$log" ] && [ -n "$unit" ] && summary="$summary [not reproduced alone]"
    if [ "$verdict" = library ] && [ -n "$unit" ] && [ -f "$unit" ]; then
      lib=$((lib + 1))
      local kept="$out/library/$(basename "$unit")"
      mv "$unit" "$kept"
      awk '/^==[0-9]+== ?ERROR/,/^SUMMARY/' "$report" >"$kept.txt"
      library_report+=("$name: $summary -- <work dir>/library/$(basename "$kept") ($(stat -c %s "$kept") bytes)")
    else
      own=$((own + 1))
      echo "  $name finding: $summary${unit:+ -- $unit}" >&2
      grep -m8 -E 'ERROR|runtime error|SUMMARY|recover-harness' "$report" | sed 's/^/    /' >&2 || true
    fi
  done
  rm -rf "$out"/tmp/damprig-fuzz-*
  local spent=$((SECONDS - t0))
  [ "$spent" -gt 0 ] || spent=1
  printf '%-8s %6s %12s %9s %8s %6s %6s %8s %8s %s\n' "$name" "$spent" "$execs" $((execs / spent)) \
    "$corp" "$cov" "$ft" "$rss" "$own" "$lib ($seeds inputs at start; $segment runs, $reload executions re-running the corpus)"
  if [ "$leaks" = 0 ] && [ "$segment" -gt 0 ]; then
    # Leaks, once over the whole corpus: libhdf5 leaks on many of its error paths, which
    # per-input leak checks would report every few seconds.
    local llog="$out/$name.leaks.log"
    (cd "$out" && env "$@" ASAN_OPTIONS="$asan_base:detect_leaks=1:fast_unwind_on_malloc=0" \
      "$bin" "${limits[@]}" -runs=1 "$corpus"/* >"$llog" 2>&1) || true
    local n_lib n_own
    n_lib=$(awk -v here="$here" "$frame_class"'
      /^(Direct|Indirect) leak/ { inleak = 1; decided = 0; next }
      inleak && /^ *#[0-9]+ 0x/ && !decided { c = cls($0); if (c == "R" || c == "C") next
        decided = 1; if (c == "D") own++; else lib++ }
      /^$/ { inleak = 0 }
      END { print (lib + 0) " " (own + 0) }' "$llog")
    read -r n_lib n_own <<<"$n_lib"
    leak_report+=("$name: $n_lib leak stacks allocated inside a library, $n_own in damprig's code, over $(ls "$corpus" | wc -l) corpus inputs -- <work dir>/$name.leaks.log")
  fi
}
want frame && run frame "$out/bin/frame" "$out/c_frame" 65536 1 ""
want csv && run csv "$out/bin/file" "$out/c_csv" 65536 1 "" FUZZ_EXT=csv
want wav && run wav "$out/bin/file" "$out/c_wav" 65536 1 "" FUZZ_EXT=wav
want sidecar && run sidecar "$out/bin/file" "$out/c_sidecar" 65536 1 "" FUZZ_EXT=sidecar
want hdf5 && run hdf5 "$out/bin/hdf5" "$out/c_hdf5" 262144 0 ""
want recover && run recover "$out/bin/recover" "$out/c_recover" 262144 0 ""
want mat && run mat "$out/bin/mat" "$out/c_mat" 65536 0 ""
want uff && run uff "$out/bin/uff" "$out/c_uff" 65536 1 "-dict=$here/bench/fuzz/uff.dict"
if [ ${#library_report[@]} -gt 0 ]; then
  echo "library crashes, by stack (inputs and stacks in <work dir>/library, <work dir> = $out):"
  printf '%s\n' "${library_report[@]}" | awk -F' -- ' '
    { n[$1]++; if (!($1 in first)) { first[$1] = $2; order[++k] = $1 } }
    END { for (i = 1; i <= k; i++) printf "  %dx %s -- first: %s\n", n[order[i]], order[i], first[order[i]] }'
fi
if [ ${#leak_report[@]} -gt 0 ]; then
  echo "leak passes:"
  printf '  %s\n' "${leak_report[@]}"
fi
exit 0
