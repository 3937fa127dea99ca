#!/usr/bin/env bash
# Known truths through the whole chain at the DEM level: for each hidden (restitution,
# friction), record the reduced Chung campaign (configs/campaigns/rig_chung_reduced.toml: 2D
# DEM, 250 and 600 rpm, 5 trials of 2 s) with that truth, then fit both with two levels: the
# scene's cheap level (2D DEM at 10 steps per contact) runs the design, 2D DEM a nested few,
# and the emulator is checked against 2D DEM at the estimate. Optionally (--single) the first
# truth again single-level at 2D DEM with the same number of model runs, for the cost and the
# interval against it; --pendulum makes the pendulum the cheap level instead; --spread=N
# adds N runs across the posterior's 90 % region to the emulator check (--verify-spread).
# Prints one markdown row per fit. Usage, from the repository root, after a Release build:
#   bench/two_level_truths.sh build/release/apps/damprig OUT_DIR [--single] [--pendulum]
#     [--spread=N] [e,mu ...]
set -euo pipefail
damprig="$(realpath "$1")"; out="$2"; shift 2
single=""; low=(); spread=(); truths=()
for a in "$@"; do
  case "$a" in
    --single) single=--single ;;
    --pendulum) low=(--low-level pendulum) ;;
    --spread=*) spread=(--verify-spread "${a#--spread=}") ;;
    *,*) truths+=("${a/,/ }") ;;
    *) echo "unknown option $a" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
[[ ${#truths[@]} -gt 0 ]] || truths=("0.35 0.12" "0.70 0.08" "0.20 0.50")
campaign=configs/campaigns/rig_chung_reduced.toml
fit=(--scene configs/calibrated/chung_reduced.toml --fit restitution_pw,friction_pw
  --discrepancy 0.002)
row() {  # result.json truth_e truth_mu label record_s
  /usr/bin/python3 - "$@" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); te, tm = float(sys.argv[2]), float(sys.argv[3])
p = {q["name"]: q for q in j["parameters"]}
runs = ", ".join(f'{l["runs"]} {l["level"]}' for l in j["levels"])
def cell(q, t):
    inside = "in" if q["ci_low"] <= t <= q["ci_high"] else "OUT"
    in99 = "in" if q.get("ci99_low", 0) <= t <= q.get("ci99_high", 1e9) else "OUT"
    return (f'{q["estimate"]:.3f} [{q["ci_low"]:.3f}, {q["ci_high"]:.3f}] {inside} (99 %: {in99}); '
            f'{q["verdict"].split(":")[0].split(" (")[0]}'
            + (f', bounded {q["bound"]["side"]} at {q["bound"]["value"]:.3f}' if q.get("bound") else ''))
v = j.get("verification") or {}
check = f'{"passed" if v.get("passed") else "FAILED"} (p {v.get("p_value", 0):.2g}, {v.get("rounds", 0)} checks)' if v else "none"
print(f'| {sys.argv[4]} | e {te}, mu {tm} | {cell(p["restitution_pw"], te)} | '
      f'{cell(p["friction_pw"], tm)} | {runs} | {check} | {j["search"]["wall_time_s"]:.0f} s | {sys.argv[5]} s |')
PY
}
echo "| fit | truth | restitution_pw: estimate [90 %], truth in it (in the 99 %), verdict | friction_pw | runs | emulator check | fit wall | recording wall |"
echo "|---|---|---|---|---|---|---|---|"
n=0
for t in "${truths[@]}"; do
  read -r e mu <<<"$t"; n=$((n + 1)); i="e${e}_mu${mu}"  # files by truth
  sed -e "s/damper.restitution_pw=0.35;damper.friction_pw=0.12/damper.restitution_pw=$e;damper.friction_pw=$mu/" \
    "$campaign" > "$out/campaign_$i.toml"
  rm -rf "$out/rec_$i"
  t0=$(date +%s.%N)
  "$damprig" -q record --campaign "$out/campaign_$i.toml" -o "$out/rec_$i" --unattended
  rec_s=$(printf '%.0f' "$(echo "$(date +%s.%N) - $t0" | bc)")
  "$damprig" -q calibrate "${fit[@]}" --measured "$out/rec_$i/campaign.json" \
    ${low[@]+"${low[@]}"} ${spread[@]+"${spread[@]}"} --level dem2d --evaluations 60 --high-evaluations 24 \
    -o "$out/two_$i.json" --scene-out "$out/two_$i.toml" -f
  row "$out/two_$i.json" "$e" "$mu" "two levels" "$rec_s"
  if [[ -n "$single" && $n == 1 ]]; then
    "$damprig" -q calibrate "${fit[@]}" --measured "$out/rec_$i/campaign.json" --level dem2d \
      --low-level none --evaluations 84 -o "$out/single_$i.json" --scene-out "$out/single_$i.toml" -f
    row "$out/single_$i.json" "$e" "$mu" "dem2d only" "$rec_s"
  fi
done
