"""Reference outputs from scipy for the damprig analysis tests.

Usage: scipy_reference.py JOB.json

JOB.json is a list of tasks; each names its inputs (raw little-endian float64 .bin files in
the job's folder) and one output file, written as raw float64. Run by the tests with
Debian's /usr/bin/python3 (scipy 1.10); the scipy version is written to version.txt.
"""
import json
import os
import sys

import numpy as np
import scipy
from scipy import signal


def load(folder, name):
    return np.fromfile(os.path.join(folder, name), dtype="<f8")


def run(task, folder):
    op = task["op"]
    if op == "butter":
        wn = task["corners_hz"]
        wn = wn[0] if len(wn) == 1 else wn
        return signal.butter(task["order"], wn, btype=task["btype"], fs=task["fs"], output="sos").ravel()
    if op in ("sosfilt", "sosfiltfilt", "sosfilt_zi"):
        sos = load(folder, task["sos"]).reshape(-1, 6)
        if op == "sosfilt_zi":
            return signal.sosfilt_zi(sos).ravel()
        x = load(folder, task["x"])
        if op == "sosfilt":
            return signal.sosfilt(sos, x)
        if "padlen" in task:
            return signal.sosfiltfilt(sos, x, padlen=task["padlen"])
        return signal.sosfiltfilt(sos, x)
    if op == "window":
        if task["periodic"]:
            return signal.get_window(task["name"], task["n"])
        return signal.get_window(task["name"], task["n"], fftbins=False)
    if op == "welch":
        x = load(folder, task["x"])
        detrend = False if task["detrend"] == "none" else task["detrend"]
        _, p = signal.welch(x, fs=task["fs"], window=task["window"], nperseg=task["nperseg"],
                            noverlap=task["noverlap"], detrend=detrend, scaling=task["scaling"],
                            average=task["average"])
        return p
    if op == "frf":
        # H1 = Pxy / Pxx, H2 = Pyy / Pyx, coherence, from scipy's csd / welch / coherence.
        x = load(folder, task["x"])
        y = load(folder, task["y"])
        detrend = False if task["detrend"] == "none" else task["detrend"]
        kw = dict(fs=task["fs"], window=task["window"], nperseg=task["nperseg"],
                  noverlap=task["noverlap"], detrend=detrend)
        _, pxy = signal.csd(x, y, **kw)
        _, pxx = signal.welch(x, **kw)
        _, pyy = signal.welch(y, **kw)
        _, coh = signal.coherence(x, y, **kw)
        h1 = pxy / pxx
        h2 = pyy / np.conj(pxy)
        return np.concatenate([h1.real, h1.imag, h2.real, h2.imag, coh])
    if op == "periodogram":
        x = load(folder, task["x"])
        detrend = False if task["detrend"] == "none" else task["detrend"]
        _, p = signal.periodogram(x, fs=task["fs"], window=task["window"], detrend=detrend,
                                  scaling=task["scaling"])
        return p
    if op == "spectrogram":
        x = load(folder, task["x"])
        detrend = False if task["detrend"] == "none" else task["detrend"]
        _, t, s = signal.spectrogram(x, fs=task["fs"], window=task["window"],
                                     nperseg=task["nperseg"], noverlap=task["noverlap"],
                                     detrend=detrend, scaling=task["scaling"], mode="psd")
        return np.concatenate([t, s.T.ravel()])
    if op == "detrend":
        x = load(folder, task["x"])
        return signal.detrend(x, type=task["type"])
    if op == "hilbert_envelope":
        return np.abs(signal.hilbert(load(folder, task["x"])))
    if op == "envelope_spectrum":
        # Independent of damprig's code path: band pass by masking rfft bins, then
        # scipy.signal.hilbert of the band-limited block, then a periodic-Hann peak amplitude.
        x = load(folder, task["x"])
        n, fs = task["nperseg"], task["fs"]
        step = n - task["noverlap"]
        f = np.fft.rfftfreq(n, 1.0 / fs)
        keep = (f >= task["band_lo_hz"]) & (f <= task["band_hi_hz"])
        w = signal.get_window("hann", n)
        acc = np.zeros(n // 2 + 1)
        blocks = 0
        for b in range(0, len(x) - n + 1, step):
            X = np.fft.rfft(x[b:b + n])
            X[~keep] = 0
            e = np.abs(signal.hilbert(np.fft.irfft(X, n)))
            e -= e.mean()
            a = 2 * np.abs(np.fft.rfft(e * w)) / w.sum()
            a[0] /= 2
            if n % 2 == 0:
                a[-1] /= 2
            acc += a * a
            blocks += 1
        kmax = int(np.floor(task["f_max_hz"] / (fs / n) + 1e-9))
        return np.sqrt(acc / blocks)[:kmax + 1]
    raise ValueError("unknown op " + op)


def main():
    job = sys.argv[1]
    folder = os.path.dirname(os.path.abspath(job))
    with open(job) as f:
        tasks = json.load(f)
    for task in tasks:
        np.asarray(run(task, folder), dtype="<f8").tofile(os.path.join(folder, task["out"]))
    with open(os.path.join(folder, "version.txt"), "w") as f:
        f.write(scipy.__version__)


if __name__ == "__main__":
    main()
