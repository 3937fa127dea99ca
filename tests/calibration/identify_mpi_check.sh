#!/bin/sh
# identify by threads and by `mpirun -np 2` (rank 0 searching, rank 1 running the model) must
# give identical results. A hammer-test FRF of the model with hidden isolators is the input:
# no time simulation, so the check takes seconds.
set -eu
cli="$1"; src="$2"; out="$3"; python="$4"
scene="$src/configs/scenes/chung2023.toml"
rm -rf "$out"; mkdir -p "$out"
"$cli" -q model frf "$scene" --f-max 1300 --set gearbox.isolator_stiffness_y_n_per_m=3e6 \
  -o "$out/truth.csv"
common="--scene $scene --frf $out/truth.csv --fit isolator_stiffness_scale,bearing_stiffness_scale --frf-band 10,1200 --evaluations 40 --seed 3"
"$cli" -q identify $common --threads 2 -o "$out/threads.json" --scene-out "$out/threads.toml"
mpirun --allow-run-as-root --oversubscribe -np 2 "$cli" -q identify $common \
  -o "$out/mpi.json" --scene-out "$out/mpi.toml"
"$python" - "$out/threads.json" "$out/mpi.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert b["search"]["evaluator"].startswith("mpi"), b["search"]["evaluator"]
assert a["search"]["evaluator"].startswith("threads"), a["search"]["evaluator"]
for key in ("parameters", "features"):
    assert a[key] == b[key], key
ea, eb = a["evaluations"]["list"], b["evaluations"]["list"]
assert len(ea) == len(eb) == a["evaluations"]["total"]
assert all(x["features"] == y["features"] and x["theta"] == y["theta"] for x, y in zip(ea, eb))
print("identify: threads and mpi agree on", len(ea), "evaluations")
PY
