#!/usr/bin/env bash
# The main job, end to end, with no hardware: installs what is missing, builds (Release),
# records a bench campaign, simulates the rig model, analyses everything with the published
# procedure, calibrates restitution and friction (on the synthetic rig), and writes an HTML report.
# Everything lands in out/demo/ (removed and rewritten on each run).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/scripts/setup.sh"
"$here/scripts/build.sh" release >/dev/null
damprig="$here/build/release/apps/damprig"
out="$here/out/demo"
rm -rf "$out"
mkdir -p "$out"
step() { printf '\n== %s\n' "$*"; }

step "1. Record a 5-trial bench campaign (signal generator as the rig; 4 conditions x 5 x 20 s)"
"$damprig" record --campaign "$here/configs/campaigns/demo_bench.toml" -o "$out/bench" --unattended
"$damprig" info "$out/bench/demo_bench_beads_600_trial01.h5"

step "2. The same recording as WAV and CSV, and back (metadata travels in a sidecar)"
"$damprig" convert "$out/bench/demo_bench_beads_600_trial01.h5" "$out/trial01.wav" --pcm pcm24
"$damprig" convert "$out/trial01.wav" "$out/trial01_back.h5"

step "3. Analyse the campaign with the published procedure (Chung et al. 2023)"
"$damprig" analyze "$out/bench/campaign.json" --json "$out/bench_analysis.json"

step "4. Simulate the Chung rig (gear-pair model): no damper vs equivalent mass, 600 rpm"
mkdir -p "$out/sim"
for kind in none equivalent_mass; do
  for trial in 1 2 3; do
    "$damprig" -q simulate "$here/configs/scenes/chung2023.toml" --rpm 600 --duration 20 --seed "$trial" \
      --set "damper.kind=$kind" --set "run.trial=$trial" -o "$out/sim/chung_${kind}_trial0${trial}.h5"
  done
done
"$damprig" analyze "$out/sim" --json "$out/sim_analysis.json"

step "5. Calibrate restitution and friction: the engine on the synthetic rig, hidden truth e=0.6, mu=0.35"
# The particle damper is not yet coupled into 'damprig simulate', so the engine is shown on the
# synthetic rig (smooth features of e and mu with trial scatter); see docs/calibration.md.
"$damprig" calibrate --scene "$here/configs/calibrated/synthetic_rig.toml" \
  --emit-measured restitution_pw=0.6,friction_pw=0.35 --trials 5 -o "$out/measured_features.json"
"$damprig" calibrate --scene "$here/configs/calibrated/synthetic_rig.toml" \
  --measured "$out/measured_features.json" --fit restitution_pw,friction_pw --evaluations 120 \
  --scene-out "$out/calibrated_scene.toml" -o "$out/calibration.json"

step "6. Report: tables, traces, spectra with mesh orders, RMS against speed, the calibration"
"$damprig" report "$out/bench/campaign.json" --calibration "$out/calibration.json" -o "$out/report.html"

printf '\nDone. Open %s in a browser (it works offline).\n' "$out/report.html"
