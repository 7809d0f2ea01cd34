#!/usr/bin/python3
"""Independent numpy check of `stereocal regress --out DIR`.

    regress_metrics.py OUT_DIR

For every case of OUT_DIR/regress.json, reads the disparity and ground truth of every frame
(cases/NAME/disparity_K.pfm, gt_K.pfm) and the masks (mask_MASK_K.pgm, nonzero = in), recomputes
every disparity metric per mask with numpy and compares it with the JSON (relative 1e-9). For
rectified-pair cases the saved ground truth is also checked against the original file / gt_scale
with the border removed. Definitions (docs/evaluation-notes.md): bad-N and D1 count a missing
estimate on a ground-truth pixel as bad; avgerr, rms and the quantiles A50-A99 (numpy's linear
percentile) are over the pixels with an estimate; density = share of ground-truth pixels with one.
Prints a JSON report; exit 0 when everything agrees, 1 otherwise.
"""
import glob
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from disparity_metrics import read_pfm, read_pgm  # noqa: E402

NAN = float("nan")


def metrics(d, g):
    """d, g: 1-D arrays over one mask's ground-truth pixels (g finite)."""
    n = g.size
    has = np.isfinite(d)
    e = np.abs(d[has] - g[has])
    missing = n - int(has.sum())

    def pct(count):
        return 100.0 * count / n if n else NAN

    out = {}
    for key, t in (("bad0_5_pct", 0.5), ("bad1_pct", 1.0), ("bad2_pct", 2.0), ("bad3_pct", 3.0),
                   ("bad4_pct", 4.0)):
        out[key] = pct(int((e > t).sum()) + missing)
    out["d1_pct"] = pct(int(((e > 3) & (e > 0.05 * np.abs(g[has]))).sum()) + missing)
    out["density_pct"] = pct(int(has.sum()))
    out["avgerr_px"] = float(e.mean()) if e.size else NAN
    out["rms_px"] = float(np.sqrt(np.mean(e * e))) if e.size else NAN
    q = np.percentile(e, [50, 90, 95, 99]) if e.size else [NAN] * 4
    for key, v in zip(("a50_px", "a90_px", "a95_px", "a99_px"), q):
        out[key] = float(v)
    return out


def same(a, b):
    a = NAN if a is None else float(a)
    b = NAN if b is None else float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def check_pair_gt(case, gt0, problems):
    inp = case["inputs"]
    raw = read_pfm(inp["gt"]) if inp["gt"].endswith(".pfm") else read_pgm(inp["gt"])
    g = np.where(np.isfinite(raw) & (raw != 0), raw / float(inp["gt_scale"]), np.nan)
    b = int(inp["border_px"])
    if b > 0:
        g[:b, :] = np.nan
        g[-b:, :] = np.nan
        g[:, :b] = np.nan
        g[:, -b:] = np.nan
    if g.shape != gt0.shape or not np.array_equal(np.isnan(g), np.isnan(gt0)) or \
            np.nanmax(np.abs(np.nan_to_num(g) - np.nan_to_num(gt0))) > 1e-6:
        problems.append({"case": case["name"], "what": "saved ground truth differs from the original / gt_scale"})


def main():
    out_dir = sys.argv[1]
    with open(os.path.join(out_dir, "regress.json")) as f:
        result = json.load(f)
    problems, checked = [], 0
    for case in result["cases"]:
        if case["status"] == "error":
            continue
        cdir = os.path.join(out_dir, "cases", case["name"])
        saved = glob.glob(os.path.join(cdir, "disparity_*.pfm"))
        frames = sorted(int(os.path.basename(p)[len("disparity_"):-4]) for p in saved)
        if not frames:
            problems.append({"case": case["name"], "what": "no saved frames"})
            continue
        per_mask = {m: ([], []) for m in case["metrics"]}
        for k in frames:
            d = read_pfm(os.path.join(cdir, f"disparity_{k}.pfm"))
            g = read_pfm(os.path.join(cdir, f"gt_{k}.pfm"))
            if k == 0 and "gt_scale" in case["inputs"]:
                check_pair_gt(case, g, problems)
            for mask in per_mask:
                sel = np.isfinite(g)
                if mask != "all":
                    sel &= read_pgm(os.path.join(cdir, f"mask_{mask}_{k}.pgm")) > 0
                per_mask[mask][0].append(d[sel])
                per_mask[mask][1].append(g[sel])
        for mask, (ds, gs) in per_mask.items():
            mine = metrics(np.concatenate(ds), np.concatenate(gs))
            for key, value in case["metrics"][mask].items():
                if key not in mine:
                    continue  # median_abs_dy_px, target_depth_error_m: not disparity metrics
                checked += 1
                if not same(mine[key], value):
                    problems.append({"case": case["name"], "mask": mask, "metric": key,
                                     "numpy": mine[key], "stereocal": value})
    print(json.dumps({"checked": checked, "problems": problems}, indent=1))
    return 0 if not problems and checked > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
