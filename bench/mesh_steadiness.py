"""Steadiness of the mesh orders across the trials of each condition.

Usage: mesh_steadiness.py ANALYSIS.json   (the JSON of `damprig analyze ... -o ANALYSIS.json`)

For every condition and mesh harmonic h, the coefficient of variation (population standard
deviation over mean) of the radial amplitude over the condition's trials, beside that of the
radial band RMS at the same line. A mesh line read at the wrong bin scatters from trial to
trial with the drive's speed while the band energy around it stays; the acceptance rule is
CV(amplitude) <= max(1 %, 3 x CV(band RMS)). Prints one line per condition and exits 1 if
any harmonic breaks the rule.
"""
import json
import statistics
import sys


def cv_percent(values):
    v = [x for x in values if x is not None]
    if len(v) < 2 or statistics.mean(v) == 0:
        return float("nan")
    return 100.0 * statistics.pstdev(v) / statistics.mean(v)


def main():
    with open(sys.argv[1]) as f:
        report = json.load(f)
    by_file = {r["file"]: r for r in report["recordings"]}
    failed = False
    for cond in report["conditions"]:
        amp, band = {}, {}
        for name in cond["files"]:
            for line in by_file[name]["gmf_harmonics"]:
                if line.get("outside_band"):
                    continue
                amp.setdefault(line["order"], []).append(line["amplitude"])
                band.setdefault(line["order"], []).append(line["band_rms"])
        cells = []
        for h in sorted(amp):
            a, b = cv_percent(amp[h]), cv_percent(band[h])
            limit = max(1.0, 3.0 * b)
            ok = a <= limit
            failed |= not ok
            cells.append("h%d %.2f%% (band %.2f%%, limit %.2f%%)%s" % (h, a, b, limit, "" if ok else " FAIL"))
        print("%-28s %d trials: %s" % (cond["id"], len(cond["files"]), "; ".join(cells)))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
