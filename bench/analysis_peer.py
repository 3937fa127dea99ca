"""scipy peer of `damprig analyze FILE` as a whole process: h5py read of /data/accel, the
stacked 4-section SOS (2 Hz HP4 + 2000 Hz LP4) run by sosfiltfilt over the whole record, the
middle segment, RMS and radial RMS, the periodic-Hann rfft of the whole segment (amplitude and
density), Welch 8192/4096 Hann, and the GMF table at 310 Hz (4 orders, +-2 bins).

Usage: /usr/bin/python3 bench/analysis_peer.py FILE.h5 SEGMENT_S
Prints the radial RMS so that the two sides can be compared.
"""
import sys

import h5py
import numpy as np
from scipy import signal


def main():
    path, segment_s = sys.argv[1], float(sys.argv[2])
    with h5py.File(path, "r") as f:
        x = f["data/accel"][...].astype(np.float64).T
    fs = 5120.0  # the benchmark's files are all at 5120 Hz
    sos = np.vstack([signal.butter(4, 2.0, "highpass", fs=fs, output="sos"),
                     signal.butter(4, 2000.0, "lowpass", fs=fs, output="sos")])
    y = signal.sosfiltfilt(sos, x, axis=-1)
    n = x.shape[-1]
    m = int(round(segment_s * fs))
    b = (n - m) // 2
    seg = y[:, b:b + m]
    rms = np.sqrt(np.mean(seg ** 2, axis=-1))
    w = signal.get_window("hann", m)
    X = np.fft.rfft(seg * w, axis=-1)
    amp = 2 * np.abs(X) / w.sum()
    dens = 2 * np.abs(X) ** 2 / (fs * (w ** 2).sum())
    _, psd = signal.welch(seg, fs=fs, window="hann", nperseg=8192, noverlap=4096,
                          detrend=False, axis=-1)
    df = fs / m
    table = []
    for h in range(1, 5):
        k = int(round(h * 310.0 / df))
        table.append((amp[:, k], dens[:, k - 2:k + 3].sum(axis=-1) * df))
    print("radial rms %.12g" % np.hypot(rms[0], rms[1]))


if __name__ == "__main__":
    main()
