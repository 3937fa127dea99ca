#!/usr/bin/env bash
# The main job, end to end, with no hardware: installs what is missing, builds (Release),
# records a bench campaign on the simulated rig (gear model + particle damper), analyses it
# with the published procedure, calibrates the beads' friction from the recordings, simulates
# the calibrated rig, fits restitution and friction together on a reduced rig recorded at 2D
# DEM (two levels), and writes an HTML report of the campaign and its calibration.
# Everything lands in out/demo/ (removed and rewritten on each run); the build's output in
# out/demo-build.log.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The Debian packages and web/node_modules: the report inlines the npm-pinned charting library
# when the CLI is built; nothing below needs more than the CLI.
"$here/scripts/setup.sh"
# Only the CLI is built, not the test suite: the terminal sees ninja's progress lines, the log
# the whole output.
mkdir -p "$here/out"
log="$here/out/demo-build.log"
echo "damprig demo: building the damprig CLI (Release); full output in $log" >&2
# pipefail: the pipeline fails when the build does (grep finding nothing to show is no failure).
if ! "$here/scripts/build.sh" release --target damprig 2>&1 | tee "$log" |
    { grep --line-buffered -E '^\[[0-9]+/[0-9]+\]' >&2 || true; }; then
  tail -n 30 "$log" >&2
  echo "damprig demo: the build failed; see $log" >&2
  exit 1
fi
damprig="$here/build/release/apps/damprig"
out="$here/out/demo"
rm -rf "$out"
mkdir -p "$out"
step() { printf '\n== %s\n' "$*"; }

# The simulated rig's trials are 2 s (the published procedure records 20 s and analyses the
# middle 10 s): the analysis takes the middle 1 s with 2048-sample Welch segments and 0.5 s
# envelope blocks.
profile=(--set segment.duration_s=1.0 --set welch.nperseg=2048 --set welch.noverlap=1024
  --set envelope.resolution_hz=2)

step "1. Record a 5-trial bench campaign on the simulated rig (rig://: gear model + steel beads)"
# 400 and 600 rpm, beads locked (the equivalent-mass baseline) and free, 5 trials of 2 s each;
# each trial has its own sensor noise, bead packing and speed/load scatter. The campaign
# hides a bead-wall friction of 0.15 for step 5 to find.
(cd "$here" && "$damprig" record --campaign configs/campaigns/rig_chung.toml -o "$out/bench" --unattended)
"$damprig" info "$out/bench/rig_chung_beads_600_trial01.h5"

step "2. The same recording as WAV and back (metadata travels in a sidecar)"
"$damprig" convert "$out/bench/rig_chung_beads_600_trial01.h5" "$out/trial01.wav" --pcm pcm24
"$damprig" convert "$out/trial01.wav" "$out/trial01_back.h5"

step "3. Analyse the campaign with the published procedure (Chung et al. 2023)"
"$damprig" analyze "$out/bench/campaign.json" "${profile[@]}" -o "$out/bench_analysis.json"

step "4. Calibrate bead-wall friction from the recordings alone (damper / baseline ratios)"
# The pendulum level (P1b) is forced: at mu = 0.15 the selector asks for 2D DEM, which costs
# about 16 CPU s per simulated second (40 calibration runs: several CPU minutes); the campaign
# was recorded at the same level.
"$damprig" calibrate --scene "$here/configs/calibrated/chung_pendulum.toml" \
  --measured "$out/bench/campaign.json" --fit friction_pw --bounds friction_pw=0.05:1.0 \
  --level pendulum --evaluations 40 --discrepancy 0.002 \
  --scene-out "$out/calibrated_scene.toml" -o "$out/calibration.json"

step "5. Simulate the rig from the calibrated scene (the fitted friction written into it)"
"$damprig" simulate "$out/calibrated_scene.toml" --rpm 600 --duration 2 --level pendulum \
  -o "$out/calibrated_600.h5"

step "5b. Fit restitution and friction together: a reduced rig recorded at 2D DEM, fitted with two levels"
# Restitution acts through bead impacts, which only the DEM levels model. The campaign (5 mm
# beads in the driven gear, 250 rpm where the beds cascade and 600 rpm where they are pinned,
# 5 trials of 2 s; hidden truth e = 0.35, mu = 0.12) is recorded at 2D DEM in under a
# minute on 2 cores (the trials are recorded side by side). The fit runs its design at the scene's cheap level (2D DEM at 10 steps per
# contact, which moves with the fine one; the pendulum, without impacts, does not) and a
# nested few at 2D DEM (co-kriging), checks the emulator against 2D DEM at the estimate, and
# writes what it identifies into the calibrated scene: about seven minutes on 2 cores.
(cd "$here" && "$damprig" record --campaign configs/campaigns/rig_chung_reduced.toml \
  -o "$out/reduced" --unattended)
"$damprig" calibrate --scene "$here/configs/calibrated/chung_reduced.toml" \
  --measured "$out/reduced/campaign.json" --fit restitution_pw,friction_pw --level dem2d \
  --evaluations 60 --high-evaluations 24 \
  --discrepancy 0.002 --scene-out "$out/calibrated_reduced.toml" -o "$out/calibration_two_level.json"
grep -E '^(restitution_pw|friction_pw) =|^# (restitution_pw|friction_pw)' "$out/calibrated_reduced.toml" || true

step "6. Identify the rig's structure from the paper's baseline numbers (three speeds)"
# The bolted-mass control's RMS at 200, 800 and 1200 rpm fit the first transmission-error
# harmonic, the isolators and the gearbox mass; 600 rpm is left out for the validation to
# predict. The committed run's command (docs/examples/identify_chung2023.json), about 22 s on
# 2 cores: the same estimates, so step 7's live rows are the committed table's.
(cd "$here" && "$damprig" identify --scene configs/scenes/chung2023.toml \
  --measured configs/validation/chung2023.toml --rows em_rms_200,em_rms_800,em_rms_1200 \
  --fit te_h1_um,isolator_stiffness_scale,gearbox_mass_scale --duration 2 --evaluations 120 \
  --profile-set segment.duration_s=1.5 --profile-set welch.nperseg=2048 \
  --profile-set welch.noverlap=1024 --profile-set envelope.resolution_hz=2 \
  -o "$out/identify.json" --scene-out "$out/chung2023_identified.toml")

step "7. The model against the published rig (Chung et al. 2023): the committed table, two rows live"
# The whole file runs in about 8 minutes on 2 cores (most of it the soft NBR beads at dem3d);
# its result is committed (docs/validation.md, docs/examples/validation_chung2023.json) and goes
# into the report. Two rows are run here on the scene step 6 identified: one it was identified
# from, one it predicts.
sed -n '/^<!-- validation table -->$/,/^<!-- end validation table -->$/p' "$here/docs/validation.md" |
  grep -v -e '^<!--' -e '^```$'
(cd "$here" && "$damprig" validate configs/validation/chung2023.toml --rows em_rms_200,em_rms_600 \
  --identified "$out/identify.json" -o "$out/validation_live.json")

step "8. Report: tables, traces, spectra with mesh orders, RMS against speed, the calibration, the validation"
"$damprig" report "$out/bench/campaign.json" "${profile[@]}" --calibration "$out/calibration_two_level.json" \
  --speed-vs-error "$here/docs/speed-vs-error.md" \
  --validation "$here/docs/examples/validation_chung2023.json" -o "$out/report.html"

printf '\nDone. Open %s in a browser (it works offline).\n' "$out/report.html"
