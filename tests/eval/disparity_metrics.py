#!/usr/bin/python3
"""Independent disparity metrics (numpy) from a saved disparity PFM and a Middlebury PGM.

    disparity_metrics.py DISPARITY.pfm GT.pgm SCALE
Ground truth = value / SCALE, 0 = unknown. The estimate is invalid where not finite. Metrics (all
variant): bad-N and D1 count invalid estimates on ground-truth pixels as bad; avgerr and rms over
pixels valid in both; density = valid fraction of ground-truth pixels. Prints JSON.
"""
import json
import sys

import numpy as np


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"Pf"
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(w * h * 4), dtype="<f4" if scale < 0 else ">f4").reshape(h, w)
    return np.flipud(data).astype(np.float64)


def read_pgm(path):
    with open(path, "rb") as f:
        raw = f.read()
    # P5 header: magic, width, height, maxval separated by whitespace, comments start with '#'.
    fields, pos = [], 0
    while len(fields) < 4:
        while raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b"#":
            pos = raw.index(b"\n", pos) + 1
            continue
        end = pos
        while not raw[end:end + 1].isspace():
            end += 1
        fields.append(raw[pos:end])
        pos = end
    assert fields[0] == b"P5"
    w, h, maxval = int(fields[1]), int(fields[2]), int(fields[3])
    pos += 1
    dtype = np.uint8 if maxval < 256 else ">u2"
    return np.frombuffer(raw[pos:], dtype=dtype, count=w * h).reshape(h, w).astype(np.float64)


def main():
    d = read_pfm(sys.argv[1])
    g = read_pgm(sys.argv[2]) / float(sys.argv[3])
    gt_mask = g > 0
    valid = np.isfinite(d) & gt_mask
    n = gt_mask.sum()
    err = np.where(valid, np.abs(np.where(np.isfinite(d), d, 0) - g), 0.0)
    invalid_on_gt = gt_mask & ~np.isfinite(d)
    out = {
        "gt_pixels": int(n),
        "bad1_pct": 100.0 * ((valid & (err > 1)).sum() + invalid_on_gt.sum()) / n,
        "bad2_pct": 100.0 * ((valid & (err > 2)).sum() + invalid_on_gt.sum()) / n,
        "bad3_pct": 100.0 * ((valid & (err > 3)).sum() + invalid_on_gt.sum()) / n,
        "d1_pct": 100.0 * ((valid & (err > 3) & (err > 0.05 * g)).sum() + invalid_on_gt.sum()) / n,
        "avgerr_px": float(err[valid].mean()),
        "rms_px": float(np.sqrt((err[valid] ** 2).mean())),
        "density_pct": 100.0 * valid.sum() / n,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
