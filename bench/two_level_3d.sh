#!/usr/bin/env bash
# Known truths through the whole chain at 3D DEM: for each hidden (restitution, friction),
# record the reduced Chung campaign (configs/campaigns/rig_chung_reduced.toml with its bead
# conditions at 3D DEM), then fit both with two levels: a 2D DEM design at 10 steps per
# contact and 8 nested 3D DEM runs (4 design points, 2 seeds each). The table in
# bench/RESULTS.md ("Recorded at 3D DEM") was measured with the campaign and scene of commit
# 1012614 (300 and 600 rpm, 5 trials of 0.6 s, seven features), where a 3D run took 230-250 s
# two at a time and each truth about 45 min on 2 cores; the present campaign's 2 s trials
# cost about 3.3x that. Prints one markdown row per fit with the recording's and the fit's
# wall time. Usage, from the repository root, after a Release build:
#   bench/two_level_3d.sh build/release/apps/damprig OUT_DIR [e,mu ...]
set -euo pipefail
damprig="$(realpath "$1")"; out="$2"; shift 2
truths=("$@")
[[ ${#truths[@]} -gt 0 ]] || truths=("0.35,0.12" "0.70,0.08" "0.20,0.50")
mkdir -p "$out"
campaign=configs/campaigns/rig_chung_reduced.toml
echo "| truth (e, mu) | restitution_pw [90 %] (99 %) | friction_pw [90 %] (99 %) | runs | fit wall | recording wall |"
echo "|---|---|---|---|---|---|"
for t in "${truths[@]}"; do
  e="${t%,*}"; mu="${t#*,}"; i="e${e}_mu${mu}"  # files by truth: reruns of one truth reuse its recording
  sed -e "s/damper.restitution_pw=0.35;damper.friction_pw=0.12/damper.restitution_pw=$e;damper.friction_pw=$mu/" \
    -e 's/level = "dem2d"/level = "dem3d"/' "$campaign" > "$out/campaign_$i.toml"
  if [[ ! -f "$out/rec_$i/campaign.json" ]]; then
    t0=$(date +%s)
    "$damprig" -q record --campaign "$out/campaign_$i.toml" -o "$out/rec_$i" --unattended
    echo $(( $(date +%s) - t0 )) > "$out/rec_$i.wall_s"
  fi
  "$damprig" -q calibrate --scene configs/calibrated/chung_reduced.toml \
    --measured "$out/rec_$i/campaign.json" --fit restitution_pw,friction_pw --discrepancy 0.002 \
    --low-level dem2d --low-set dem:damper.time_step.steps_per_contact=10 --level dem3d \
    --evaluations 40 --high-evaluations 8 --high-initial-points 4 --high-replicates 2 \
    -o "$out/two3d_$i.json" --scene-out "$out/two3d_$i.toml" -f
  /usr/bin/python3 - "$out/two3d_$i.json" "$e" "$mu" "$(cat "$out/rec_$i.wall_s" 2>/dev/null || echo '?')" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); te, tm = float(sys.argv[2]), float(sys.argv[3])
p = {q["name"]: q for q in j["parameters"]}
runs = " + ".join(f'{l["runs"]} {l["level"]}' for l in j["levels"])
def cell(q, t):
    v = q["verdict"].split(":")[0].split(" (")[0]
    flag = "" if q["ci99_low"] <= t <= q["ci99_high"] else " **truth outside the 99 %**"
    return (f'{q["estimate"]:.3f} [{q["ci_low"]:.3f}, {q["ci_high"]:.3f}] '
            f'({q["ci99_low"]:.3f}, {q["ci99_high"]:.3f}), {v}{flag}')
print(f'| {te}, {tm} | {cell(p["restitution_pw"], te)} | {cell(p["friction_pw"], tm)} | '
      f'{runs} | {j["search"]["wall_time_s"]:.0f} s | {sys.argv[4]} s |')
PY
done
