#!/bin/sh
# Calibration proven on known truth from recordings alone: the simulated rig (rig://) records a
# 5-trial campaign at 400 and 600 rpm, baseline (beads locked) and beads, with a hidden
# bead-wall friction of 0.15, sensor noise and trial scatter; `damprig calibrate` then fits
# friction from campaign.json and must bracket the truth and land within 0.05 of it.
set -eu
cli="$1"; src="$2"; out="$3"; python="$4"
rm -rf "$out"; mkdir -p "$out"
cd "$src"
sed -e 's/^trial_duration_s = .*/trial_duration_s = 1/' -e 's/^name = .*/name = "truth"/' \
  configs/campaigns/rig_chung.toml > "$out/campaign.toml"
"$cli" -q record --campaign "$out/campaign.toml" -o "$out/rec" --unattended
"$cli" -q calibrate --scene configs/calibrated/chung_pendulum.toml --measured "$out/rec/campaign.json" \
  --fit friction_pw --bounds friction_pw=0.05:1.0 --level pendulum --evaluations 30 --threads 2 \
  --discrepancy 0.002 --seed 5 -o "$out/result.json" --scene-out "$out/calibrated.toml"
"$python" - "$out/result.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
p = {q["name"]: q for q in r["parameters"]}["friction_pw"]
truth = 0.15
print("friction_pw", p["estimate"], [p["ci_low"], p["ci_high"]], p["verdict"])
assert r["model_level"] == "pendulum", r["model_level"]
assert p["identifiable"], p["verdict"]
assert p["ci_low"] <= truth <= p["ci_high"], (p["ci_low"], p["ci_high"])
assert abs(p["estimate"] - truth) < 0.05, p["estimate"]
assert r["evaluations"]["total"] <= 200
names = {f["name"] for f in r["features"]}
assert any(n.endswith(".ratio") for n in names), names
PY
# The calibrated scene runs as it is, with the fitted friction in it.
"$cli" -q simulate "$out/calibrated.toml" --rpm 400 --duration 0.2 --level pendulum -o "$out/calibrated.h5"
"$python" - "$out/result.json" "$out/calibrated.toml" <<'PY'
import json, sys, tomllib
r = json.load(open(sys.argv[1]))
est = {q["name"]: q for q in r["parameters"]}["friction_pw"]["estimate"]
scene = tomllib.load(open(sys.argv[2], "rb"))
assert scene["damper"]["kind"] == "particles", scene["damper"]
assert abs(scene["damper"]["friction_pw"] - est) < 1e-12, (scene["damper"]["friction_pw"], est)
print("calibrated scene runs with friction_pw", est)
PY
