"""scipy peer of bench/analysis_bench.cpp: the same procedure on the same synthetic data.

Usage: /usr/bin/python3 bench/analysis_bench.py DURATION_S SEGMENT_S REPEATS
Times the whole pipeline per run (data generation excluded) and prints the median.
"""
import sys
import time

import numpy as np
from scipy import signal


def make(duration_s, fs=5120.0):
    n = int(duration_s * fs)
    i = np.arange(n)
    ph = 2 * np.pi * ((31 * i) % 512) / 512.0
    rng = np.random.default_rng(1)
    x = np.empty((3, n))
    for c in range(3):
        a = 2.0 / (c + 1)
        x[c] = 0.5 + a * np.sin(ph) + 0.3 * a * np.sin(2 * ph) + rng.normal(0.0, 0.3, n)
    return x


def analyze(x, fs, segment_s, gmf=310.0, harmonics=4, band_bins=2):
    sos = np.vstack([signal.butter(4, 2.0, "highpass", fs=fs, output="sos"),
                     signal.butter(4, 2000.0, "lowpass", fs=fs, output="sos")])
    y = signal.sosfiltfilt(sos, x, axis=-1)
    n = x.shape[-1]
    m = int(round(segment_s * fs))
    b = (n - m) // 2
    seg = y[:, b:b + m]
    rms = np.sqrt(np.mean(seg ** 2, axis=-1))
    radial = np.hypot(rms[0], rms[1])
    w = signal.get_window("hann", m)
    X = np.fft.rfft(seg * w, axis=-1)
    amp = 2 * np.abs(X) / w.sum()
    dens = 2 * np.abs(X) ** 2 / (fs * (w ** 2).sum())
    f, psd = signal.welch(seg, fs=fs, window="hann", nperseg=8192, noverlap=4096,
                          detrend=False, axis=-1)
    df = fs / m
    table = []
    for h in range(1, harmonics + 1):
        k = int(round(h * gmf / df))
        table.append((amp[:, k], dens[:, k - band_bins:k + band_bins + 1].sum(axis=-1) * df))
    return radial, psd, table


def main():
    duration, segment, repeats = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
    fs = 5120.0
    x = make(duration, fs)
    times = []
    radial = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        radial, _, _ = analyze(x, fs, segment)
        times.append(time.perf_counter() - t0)
    times.sort()
    med = times[len(times) // 2]
    frames = x.shape[-1]
    print("scipy    duration %.0f s  segment %.0f s  frames %d  median %.4f s (min %.4f, max %.4f, "
          "n=%d)  %.3g frames/s  [radial %.6f]" % (duration, segment, frames, med, times[0],
                                                   times[-1], repeats, frames / med, radial))


if __name__ == "__main__":
    main()
