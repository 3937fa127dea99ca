#!/bin/sh
# Restitution and friction through the whole chain at the DEM level: the simulated rig
# records the reduced Chung campaign at 2D DEM (hidden e = 0.35, mu = 0.12), and `calibrate`
# fits both with the scene's two levels (a design at 2D DEM of 10 steps per contact, nested
# runs at the default 30) and checks its emulator against 2D DEM at the estimate. To stay
# within a few minutes the campaign has 3 trials of 1 s here (5 of 2 s in
# configs/campaigns/rig_chung_reduced.toml) and the scene runs 1 s, analysed over 0.8 s; the
# full campaign's fits are in bench/RESULTS.md ("Two-level calibration"). The check: the truth
# lies in both 99 % intervals, nothing is called identified away from the truth, both levels
# ran, the emulator check ran, the model-form check passed, and the calibrated scene holds
# what was identified.
set -eu
cli="$1"; src="$2"; out="$3"; python="$4"
rm -rf "$out"; mkdir -p "$out"
cd "$src"
sed -e 's/^trials = .*/trials = 3/' -e 's/^trial_duration_s = .*/trial_duration_s = 1.0/' \
  -e 's/^name = .*/name = "two_level_truth"/' \
  configs/campaigns/rig_chung_reduced.toml > "$out/campaign.toml"
# The scene's relative paths are made absolute, so that its copy works from $out.
sed -e "s|\"\\.\\./|\"$src/configs/|g" -e 's/^duration_s = .*/duration_s = 1.0/' \
  -e 's/segment.duration_s=1.6/segment.duration_s=0.8/' \
  configs/calibrated/chung_reduced.toml > "$out/scene.toml"
"$cli" -q record --campaign "$out/campaign.toml" -o "$out/rec" --unattended
"$cli" -q calibrate --scene "$out/scene.toml" --measured "$out/rec/campaign.json" \
  --fit restitution_pw,friction_pw --level dem2d --evaluations 30 \
  --high-evaluations 12 --high-initial-points 4 --discrepancy 0.002 --threads 2 --seed 5 \
  -o "$out/result.json" --scene-out "$out/calibrated.toml"
"$python" - "$out/result.json" "$out/calibrated.toml" <<'PY'
import json, sys, tomllib
r = json.load(open(sys.argv[1]))
truth = {"restitution_pw": 0.35, "friction_pw": 0.12}
assert [l["level"] for l in r["levels"]] == [
    "dem2d (dem:damper.time_step.steps_per_contact=10)", "dem2d"], r["levels"]
assert r["levels"][1]["runs"] >= 8 and r["levels"][1]["failed"] == 0, r["levels"]
assert not r["model_form"]["discrepancy"], r["model_form"]["message"]
for p in r["parameters"]:
    t = truth[p["name"]]
    print(p["name"], p["estimate"], [p["ci_low"], p["ci_high"]], [p["ci99_low"], p["ci99_high"]],
          p["verdict"])
    assert p["ci99_low"] <= t <= p["ci99_high"], (p["name"], p["ci99_low"], p["ci99_high"])
    if p["identifiable"]:
        assert abs(p["estimate"] - t) <= 0.05, (p["name"], p["estimate"])
    assert "regimes" in p and p["regimes"], p
assert all(e.get("rho") is not None for e in r["emulators"]), r["emulators"]
assert r["verification"] is not None and r["verification"]["runs"] >= 1, r["verification"]
for p in r["parameters"]:
    if p["identifiable"]:
        assert r["verification"]["passed"], r["verification"]["message"]
scene = tomllib.load(open(sys.argv[2], "rb"))
assert scene["damper"]["kind"] == "particles", scene["damper"]
for p in r["parameters"]:
    if p["identifiable"]:
        assert abs(scene["damper"][p["name"]] - p["estimate"]) < 1e-12
print("two-level chain ok:", r["levels"], r["search"]["wall_time_s"], "s")
PY
