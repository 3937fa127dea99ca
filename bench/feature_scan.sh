#!/usr/bin/env bash
# Which features carry restitution and friction, and how smoothly: the calibration scene's
# simulator (the same runs a fit makes) at the four corners e, mu of a box, several seeds
# each, one speed at a time; per feature the mean ratio and run-to-run sd at every corner, the
# main effects of e and mu as z = effect / (sd / sqrt(5 trials of a campaign)). Four corners
# see main effects only: a feature that jumps between them (a band the bed's own motion sweeps
# through) shows in a fit's design, not here. Candidate features default to the scene's own plus radial third-octave bands
# of 500-2000 Hz. Usage, from the repository root, after a Release build:
#   bench/feature_scan.sh build/release/apps/damprig OUT_DIR [RPM ...]
# Environment: SCENE (default configs/calibrated/chung_reduced.toml), SEEDS (default 4),
# CORNERS (default "0.2,0.08 0.2,0.3 0.8,0.08 0.8,0.3"), FEATURES (a TOML list), LEVEL (dem2d).
set -euo pipefail
damprig="$(realpath "$1")"; out="$2"; shift 2
rpms=("$@"); [[ ${#rpms[@]} -gt 0 ]] || rpms=(250 600)
scene="${SCENE:-configs/calibrated/chung_reduced.toml}"
seeds="${SEEDS:-4}"
corners="${CORNERS:-0.2,0.08 0.2,0.3 0.8,0.08 0.8,0.3}"
level="${LEVEL:-dem2d}"
features="${FEATURES:-[\"radial_rms\", \"gmf.h1.band_rms.radial\", \"kurtosis.x\", \"kurtosis.y\", \"third_octave.500hz.radial\", \"third_octave.630hz.radial\", \"third_octave.800hz.radial\", \"third_octave.1000hz.radial\", \"third_octave.1250hz.radial\", \"third_octave.1600hz.radial\", \"third_octave.2000hz.radial\"]}"
mkdir -p "$out"
src="$(pwd)"; dir="$(cd "$(dirname "$scene")" && pwd)"
for r in "${rpms[@]}"; do
  # The scene at one speed with the candidate features; its relative paths made absolute.
  sed -e "s|\"\\.\\./|\"$dir/../|g" -e "s/^rpm = .*/rpm = [$r.0]/" -e "s/^features = .*/features = $features/" \
    "$src/$scene" > "$out/scene_$r.toml"
  for c in $corners; do
    e="${c%,*}"; mu="${c#*,}"
    f="$out/r${r}_e${e}_mu${mu}.json"
    [[ -s "$f" ]] || "$damprig" -q calibrate --scene "$out/scene_$r.toml" --level "$level" \
      --emit-measured "restitution_pw=$e,friction_pw=$mu" --trials "$seeds" -o "$f" -f
  done
done
/usr/bin/python3 - "$out" "$corners" "${rpms[@]}" <<'PY'
import json, sys, math
out, corners, rpms = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
cs = [tuple(c.split(",")) for c in corners]
for r in rpms:
    data = {c: {f["name"]: f["trials"] for f in json.load(open(f"{out}/r{r}_e{c[0]}_mu{c[1]}.json"))["features"]} for c in cs}
    names = list(data[cs[0]].keys())
    es = sorted({c[0] for c in cs}, key=float); ms = sorted({c[1] for c in cs}, key=float)
    print(f"\n{r} rpm: mean (sd) per corner e/mu; z = main effect / (sd / sqrt 5)")
    print("| feature | " + " | ".join(f"{c[0]}/{c[1]}" for c in cs) + " | effect of e (z) | effect of mu (z) |")
    print("|---|" + "---|" * (len(cs) + 2))
    for n in names:
        mean = {}; sds = []
        for c in cs:
            v = data[c][n]; m = sum(v) / len(v)
            s = math.sqrt(sum((x - m) ** 2 for x in v) / max(len(v) - 1, 1))
            mean[c] = m; sds.append(s)
        sd = math.sqrt(sum(s * s for s in sds) / len(sds))
        def eff(axis):
            lo, hi = (es[0], es[-1]) if axis == 0 else (ms[0], ms[-1])
            d = [mean[c] - mean[tuple(lo if k == axis else c[k] for k in (0, 1))]
                 for c in cs if c[axis] == hi and tuple(lo if k == axis else c[k] for k in (0, 1)) in mean]
            return sum(d) / len(d) if d else float("nan")
        z = lambda x: x / (sd / math.sqrt(5)) if sd > 0 else float("inf")
        de, dm = eff(0), eff(1)
        cells = " | ".join(f"{mean[c]:.4f} ({s:.4f})" for c, s in zip(cs, sds))
        print(f"| {n} | {cells} | {100*de:+.2f} % ({z(de):+.1f}) | {100*dm:+.2f} % ({z(dm):+.1f}) |")
PY
