"""scipy peer of `damprig analyze FILE` as a whole process: h5py read of /data/accel, then the
same minimal pipeline as bench/analysis_bench.py (stacked 4-section SOS run by sosfiltfilt over
the whole record, middle segment, RMS and radial RMS, periodic-Hann rfft of the whole segment,
Welch 8192/4096 Hann, GMF table at 310 Hz).

Usage: /usr/bin/python3 bench/analysis_peer.py FILE.h5 SEGMENT_S
Prints the radial RMS so that the two sides can be compared.
"""
import sys

import h5py
import numpy as np

from analysis_bench import analyze


def main():
    path, segment_s = sys.argv[1], float(sys.argv[2])
    with h5py.File(path, "r") as f:
        x = f["data/accel"][...].astype(np.float64).T
    radial, _, _ = analyze(x, 5120.0, segment_s)  # the benchmark's files are all at 5120 Hz
    print("radial rms %.12g" % radial)


if __name__ == "__main__":
    main()
