#!/bin/sh
# The same calibration by threads and by `mpirun -np 2` (rank 0 searching, rank 1 running the
# model) must give identical results: seeds are per evaluation, results ordered by id.
set -eu
cli="$1"; src="$2"; out="$3"; python="$4"
scene="$src/configs/calibrated/synthetic_rig.toml"
rm -rf "$out"; mkdir -p "$out"
"$cli" -q calibrate --scene "$scene" --emit-measured restitution_pw=0.6,friction_pw=0.35 \
  --trials 5 -o "$out/measured.json"
base="--scene $scene --measured $out/measured.json --fit restitution_pw,friction_pw --seed 3"
common="$base --evaluations 50"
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

# The two-level path: cheap design on rank 1 and the expensive nested runs, the same ids,
# levels and results as the threads.
two="$base --low-level synthetic_friction_only --evaluations 40 --high-evaluations 10"
"$cli" -q calibrate $two --threads 2 -o "$out/threads2.json" --scene-out "$out/threads2.toml"
mpirun --allow-run-as-root --oversubscribe -np 2 "$cli" -q calibrate $two \
  -o "$out/mpi2.json" --scene-out "$out/mpi2.toml"
"$python" - "$out/threads2.json" "$out/mpi2.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert b["search"]["evaluator"].startswith("mpi"), b["search"]["evaluator"]
assert [l["level"] for l in a["levels"]] == ["synthetic_friction_only", "synthetic"], a["levels"]
for key in ("parameters", "correlation", "features", "levels", "information", "model_form"):
    if key == "levels":
        assert [(l["level"], l["runs"]) for l in a[key]] == [(l["level"], l["runs"]) for l in b[key]]
    else:
        assert a[key] == b[key], key
ea, eb = a["evaluations"]["list"], b["evaluations"]["list"]
assert len(ea) == len(eb) == a["evaluations"]["total"]
assert any(x["level"] == 1 for x in ea)
assert all(x["features"] == y["features"] and x["level"] == y["level"] for x, y in zip(ea, eb))
print("two levels: threads and mpi agree on", len(ea), "evaluations")
PY
