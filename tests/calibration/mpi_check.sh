#!/bin/sh
# The same calibration by threads and by `mpirun -np 2` (rank 0 searching, rank 1 running the
# model) must give identical results: seeds are per evaluation, results ordered by id.
set -eu
cli="$1"; src="$2"; out="$3"; python="$4"
scene="$src/configs/calibrated/synthetic_rig.toml"
rm -rf "$out"; mkdir -p "$out"
"$cli" -q calibrate --scene "$scene" --emit-measured restitution_pw=0.6,friction_pw=0.35 \
  --trials 5 -o "$out/measured.json"
common="--scene $scene --measured $out/measured.json --fit restitution_pw,friction_pw --evaluations 50 --seed 3"
"$cli" -q calibrate $common --threads 2 -o "$out/threads.json" --scene-out "$out/threads.toml"
mpirun --allow-run-as-root --oversubscribe -np 2 "$cli" -q calibrate $common \
  -o "$out/mpi.json" --scene-out "$out/mpi.toml"
"$python" - "$out/threads.json" "$out/mpi.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert b["search"]["evaluator"].startswith("mpi"), b["search"]["evaluator"]
assert a["search"]["evaluator"].startswith("threads"), a["search"]["evaluator"]
for key in ("parameters", "correlation", "features", "landscape"):
    assert a[key] == b[key], key
ea, eb = a["evaluations"]["list"], b["evaluations"]["list"]
assert len(ea) == len(eb) == a["evaluations"]["total"]
assert all(x["features"] == y["features"] and x["theta"] == y["theta"] for x, y in zip(ea, eb))
print("threads and mpi agree on", len(ea), "evaluations")
PY
