#!/usr/bin/env python3
"""Load a damprig HDF5 recording with nothing but h5py and numpy.

    from load_recording import load
    rec = load("trial01.h5")
    rec["samples"]            # (n_frames, n_channels) float32, NaN where frames were lost
    rec["sample_rate_hz"]     # t[i] = (rec["first_sample_index"] + i) / rec["sample_rate_hz"]
    rec["channels"][0]        # {"name": "acc_x", "axis": "x", "unit": "m/s^2", ...}
    rec["meta"]["rpm"], rec["gaps"], rec["summary"]
    rec["blocks"]             # numpy structured array, one row per block read from the driver:
                              # start_index, length, host_utc_ns, host_mono_ns, device_time_ns, flags
    fit_rate(rec)             # effective sample rate from the host clock, and its ppm

Run as a script it prints a JSON digest of the file (used by damprig's tests).
Layout and field meanings: docs/file-format.md.
"""
import json
import sys

import h5py
import numpy as np


def _open(path):
    try:
        return h5py.File(path, "r")
    except OSError:
        # A file whose writer is still running, or was killed, carries HDF5's "open for
        # write" flag and a plain open refuses it. A SWMR reader reads it consistently up
        # to the last flush. Never run `h5clear -s` on such a file: it truncates it.
        return h5py.File(path, "r", libver="latest", swmr=True)


def _py(value):
    """HDF5 attribute value -> plain Python (str, int, float, list)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray):
        return [_py(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _blocks(f, counters, end_index):
    """Rows of /acq/blocks whose samples are committed (none in files without the table)."""
    if "acq/blocks" not in f or len(counters) < 4:
        return np.zeros(0, dtype=[("start_index", "<i8"), ("length", "<i8")])
    rows = f["acq/blocks"][: int(counters[3])]
    return rows[rows["start_index"] + rows["length"] <= end_index]


def fit_rate(rec):
    """Least-squares fit of host CLOCK_MONOTONIC time against each block's end index.

    Returns (rate_hz, ppm vs the nominal rate), or None with fewer than 2 timed blocks.
    Meaningful when /acq/blocks@source_paced is 1 (the source delivers at the real rate).
    """
    b = rec["blocks"]
    if len(b) < 2 or "host_mono_ns" not in b.dtype.names:
        return None
    x = (b["start_index"] + b["length"]).astype(np.float64)
    y = (b["host_mono_ns"] - b["host_mono_ns"][0]).astype(np.float64) * 1e-9
    slope = np.polyfit(x - x[0], y, 1)[0]
    rate = 1.0 / slope
    return rate, (rate / rec["sample_rate_hz"] - 1.0) * 1e6


def load(path):
    with _open(path) as f:
        accel = f["data/accel"]
        counters = f["acq/counters"][:]
        # Rows past frames_committed may be unflushed fill after a crash: never read them.
        n = min(int(counters[0]), accel.shape[0])
        samples = accel[:n]
        a = {k: _py(v) for k, v in accel.attrs.items()}
        channels = [
            {
                "name": a["channel_names"][c],
                "axis": a["axis_names"][c],
                "unit": a["units"][c],
                "sensor_id": a["sensor_id"][c],
                "sensitivity_mv_per_g": a["sensitivity_mv_per_g"][c],
                "scale": a["scale"][c],
                "offset": a["offset"][c],
                "full_scale": a["full_scale"][c],
            }
            for c in range(samples.shape[1])
        ]
        meta = {k: _py(v) for k, v in f["recording"].attrs.items()}
        meta["config_toml"] = _py(f["recording/config_toml"][()])
        meta["extra"] = {k: _py(v) for k, v in f["recording/extra"].attrs.items()}
        summary = {k: _py(v) for k, v in f["summary"].attrs.items()}
        n_gaps = int(counters[2])
        blocks = _blocks(f, counters, int(accel.attrs["first_sample_index"]) + n)
        cause_names = _py(f["acq/gaps"].attrs["cause_names"])
        gaps = [
            {"start_index": int(g["start_index"]), "length": int(g["length"]),
             "cause": cause_names[int(g["cause"])]}
            for g in f["acq/gaps"][:n_gaps]
        ]
    return {
        "samples": samples,
        "sample_rate_hz": float(a["sample_rate_hz"]),
        "first_sample_index": int(a["first_sample_index"]),
        "start_time_utc": a["start_time_utc"],
        "channels": channels,
        "meta": meta,
        "gaps": gaps,
        "blocks": blocks,
        "summary": summary,
        "clean_close": int(summary.get("clean_close", 0)) == 1,
    }


def _digest(rec):
    x = rec["samples"].astype(np.float64)
    finite = np.where(np.isfinite(x), x, 0.0)
    return {
        "n_frames": int(x.shape[0]),
        "n_channels": int(x.shape[1]),
        "dtype": str(rec["samples"].dtype),
        "sample_rate_hz": rec["sample_rate_hz"],
        "first_sample_index": rec["first_sample_index"],
        "start_time_utc": rec["start_time_utc"],
        "channel_names": [c["name"] for c in rec["channels"]],
        "units": [c["unit"] for c in rec["channels"]],
        "sum": finite.sum(axis=0).tolist(),
        "nan_count": np.isnan(x).sum(axis=0).tolist(),
        "first_row": finite[0].tolist() if len(x) else [],
        "last_row": finite[-1].tolist() if len(x) else [],
        "meta": rec["meta"],
        "gaps": rec["gaps"],
        "n_blocks": int(len(rec["blocks"])),
        "clean_close": rec["clean_close"],
    }


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: load_recording.py FILE.h5")
    print(json.dumps(_digest(load(sys.argv[1])), allow_nan=True))
