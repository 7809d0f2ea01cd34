#!/usr/bin/python3
"""The table of bench/bench_kitti.sh, computed from the files its runs wrote.

    bench/kitti_table.py WORK [--json OUT]

WORK/cal/calibration.json is the drive's own calibration (every run's --init); each run folder
WORK/runs/NAME holds change.json (the known change: right_rotation_deg R,P,Y in calibration.json's
relative_deg convention, right_focal_scale F), per method (sre, epipolar) METHOD/calibration.json,
METHOD.wall_s, METHOD.exit, METHOD.log, and eval/summary.json (stereocal eval with --cal init=...,
sre=..., epipolar=...). Per run and calibration (init, sre, epipolar):

- recovery (perturbed runs): the change a method found, left_from_right(unchanged run)^T *
  left_from_right(this run), as roll / pitch / yaw, minus the known (R, P, Y); the right/left focal
  ratio found (this run's over the unchanged run's) over F, minus 1. On the unchanged run the
  same columns give the move from the drive's calibration (its true change is unknown).
- against LiDAR: depth_vs_lidar.fit yaw_error_deg (this calibration's yaw minus the one the LiDAR
  sees) and depth_scale_error_pct (s - 1: the f * B scale error).
- coverage: the largest |error| / reported 1-sigma over the LiDAR yaw and scale errors and, on a
  perturbed run, the recovery errors; only parameters the method estimated (free and not held by
  the prior) count, since a held one reports the prior's sigma, not this run's.
- targets (accepted calibrations): docs/real-data.md's list, from the issue's "do no harm".
Markdown on stdout; --json OUT writes the same rows (docs/schemas/kitti_table.schema.json).
Exit 2 naming the file when an input is missing or not JSON.
"""
import argparse
import json
import math
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "report"))
from report_inputs import InputError, read_json  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from kitti_drive import rot_x, rot_y, rot_z  # noqa: E402

METHODS = ("init", "sre", "epipolar")
# Targets of a calibration that is accepted (docs/real-data.md "Targets").
LIDAR_YAW_DEG = 0.01        # |yaw - LiDAR yaw|
LIDAR_SCALE_PCT = 0.5       # |f B scale error|, or no further from LiDAR than the initial one
                            # on the unchanged session
UNCHANGED_ROLL_PITCH_DEG = 0.04
RECOVERY_YAW_DEG = 0.01
RECOVERY_ROLL_PITCH_DEG = 0.02
RECOVERY_RATIO_PCT = 0.05
MAX_COVERAGE = 3.0


def left_from_right_deg(rel):
    """left_from_right = Ry(yaw) Rx(pitch) Rz(roll), the relative_deg convention (degrees)."""
    return rot_y(math.radians(rel[2])) @ rot_x(math.radians(rel[1])) @ rot_z(math.radians(rel[0]))


def relative_deg(R):
    """(roll, pitch, yaw) in degrees of a left_from_right = Ry(yaw) Rx(pitch) Rz(roll)."""
    yaw = math.atan2(R[0, 2], R[2, 2])
    pitch = math.asin(-R[1, 2])
    roll = math.atan2(R[1, 0], R[1, 1])
    return np.degrees([roll, pitch, yaw])


def calibration(path):
    """The figures of one calibration.json the table needs."""
    c = read_json(path, "calibration")
    try:
        rt = np.asarray(c["right_from_left"]["rt"], dtype=float)
        left_fx, right_fx = c["left"]["intrinsics"][0], c["right"]["intrinsics"][0]
        state = c["state"]
    except (KeyError, IndexError, TypeError) as e:
        raise InputError(f"{path}: not a calibration.json ({e!r} missing)") from e
    left_from_right = cv2.Rodrigues(rt[:3])[0].T
    return {"left_from_right": left_from_right, "focal_ratio": right_fx / left_fx,
            "left_fx": left_fx, "sigma": estimated_sigmas(c, left_fx),
            "accepted": c.get("accepted"), "reasons": c.get("acceptance", {}).get("reasons", []),
            "held": c.get("observability", {}).get("held_by_prior", []), "state": state}


def estimated_sigmas(c, left_fx):
    """1-sigma of what the table compares, for the parameters this calibration estimated:
    roll / pitch / yaw (deg), focal ratio and depth scale (%)."""
    st = c.get("state", {})
    names = st.get("names", [])
    free = set(st.get("free") or []) - set(c.get("observability", {}).get("held_by_prior", []))
    sig = dict(zip(names, st.get("sigma", [])))
    out = {n: math.degrees(sig[n]) for n in ("roll", "pitch", "yaw") if n in free}
    if "right.focal_ratio" in free:
        out["focal_ratio"] = 100 * sig["right.focal_ratio"]
    elif {"left.fx", "right.fx"} <= free and "covariance" in st:
        out["focal_ratio"] = ratio_sigma_pct(st, c["left"]["intrinsics"][0], c["right"]["intrinsics"][0])
    if "left.fx" in free:  # the baseline is held: f * B moves with the focal length
        out["depth_scale"] = 100 * sig["left.fx"] / left_fx
    return out


def ratio_sigma_pct(st, left_fx, right_fx):
    """1-sigma of right.fx / left.fx in % from the state covariance (first order)."""
    names = st.get("covariance_names") or st["names"]
    cov = np.asarray(st["covariance"], dtype=float).reshape(len(names), len(names))
    i, j = names.index("left.fx"), names.index("right.fx")
    g = np.array([-1.0 / left_fx, 1.0 / right_fx])  # d log(ratio) / d(left.fx, right.fx)
    sub = cov[np.ix_([i, j], [i, j])]
    return 100 * math.sqrt(max(float(g @ sub @ g), 0.0))


def lidar_fit(summary, name):
    """(yaw error deg, depth scale error %) of calibration NAME in an eval summary, or Nones."""
    fit = summary.get("calibrations", {}).get(name, {}).get("depth_vs_lidar", {}).get("fit", {})
    if not fit.get("ok"):
        return None, None
    return fit["yaw_error_deg"], fit["depth_scale_error_pct"]


def change_from(ref, cal):
    """The right camera's change from calibration ref to cal: roll, pitch, yaw (deg), focal ratio."""
    rpy = relative_deg(ref["left_from_right"].T @ cal["left_from_right"])
    return rpy, cal["focal_ratio"] / ref["focal_ratio"]


def method_status(run_dir, method):
    """(calibration or None, status text, wall time s or None)."""
    code_file = os.path.join(run_dir, f"{method}.exit")
    if not os.path.exists(code_file):
        return None, "not run", None
    code = open(code_file).read().strip()
    wall = float(open(os.path.join(run_dir, f"{method}.wall_s")).read())
    if code != "0":
        return None, f"failed (exit {code}): {last_line(os.path.join(run_dir, f'{method}.log'))}", wall
    cal = calibration(os.path.join(run_dir, method, "calibration.json"))
    status = "yes" if cal["accepted"] else "no: " + "; ".join(cal["reasons"])
    return cal, status, wall


def last_line(path):
    lines = [x.strip() for x in open(path, errors="replace")] if os.path.exists(path) else []
    return next((x for x in reversed(lines) if x), "(no log)")


def row_figures(row, cal, ref, change, lidar, init_scale):
    """Fill the recovery, LiDAR, coverage and target figures of one row."""
    row["lidar_yaw_err_deg"], row["lidar_scale_err_pct"] = lidar
    errors = {}  # name -> (error, 1-sigma name)
    if ref is not None:
        rpy, ratio = change_from(ref, cal)
        known = np.asarray(change["right_rotation_deg"], dtype=float)
        d = rpy - known
        row.update({"roll_err_deg": d[0], "pitch_err_deg": d[1], "yaw_err_deg": d[2],
                    "focal_ratio_err_pct": 100 * (ratio / change["right_focal_scale"] - 1)})
        if change["name"] != "unchanged":
            errors.update({"roll": (d[0], "roll"), "pitch": (d[1], "pitch"), "yaw": (d[2], "yaw"),
                           "focal ratio": (row["focal_ratio_err_pct"], "focal_ratio")})
    if lidar[0] is not None:
        errors["LiDAR yaw"] = (lidar[0], "yaw")
        errors["LiDAR scale"] = (lidar[1], "depth_scale")
    row["coverage"], row["coverage_of"] = coverage(errors, cal["sigma"])
    row["held"] = cal["held"]
    if cal["accepted"] and ref is not None:  # a selfcal result with its reference run
        row["target_misses"] = target_misses(row, change["name"] == "unchanged", init_scale)


def coverage(errors, sigma):
    """max |error| / 1-sigma over the errors whose parameter has a sigma, and which one."""
    ratios = {n: abs(e) / sigma[s] for n, (e, s) in errors.items() if sigma.get(s, 0) > 0}
    if not ratios:
        return None, None
    worst = max(ratios, key=ratios.get)
    return ratios[worst], worst


def target_misses(row, unchanged, init_scale):
    """The targets an accepted calibration misses, in words (empty: all met)."""
    misses = []
    yaw, scale = row["lidar_yaw_err_deg"], row["lidar_scale_err_pct"]
    if yaw is None:
        misses.append("no LiDAR fit")
    else:
        if abs(yaw) > LIDAR_YAW_DEG:
            misses.append(f"LiDAR yaw {yaw:+.4f} deg")
        if abs(scale) > LIDAR_SCALE_PCT and (init_scale is None or abs(scale) > abs(init_scale)):
            misses.append(f"LiDAR scale {scale:+.2f} %")
    limit = UNCHANGED_ROLL_PITCH_DEG if unchanged else RECOVERY_ROLL_PITCH_DEG
    for axis in ("roll", "pitch"):
        if abs(row[f"{axis}_err_deg"]) > limit:
            misses.append(f"{axis} {row[f'{axis}_err_deg']:+.4f} deg")
    if not unchanged:
        if abs(row["yaw_err_deg"]) > RECOVERY_YAW_DEG:
            misses.append(f"yaw {row['yaw_err_deg']:+.4f} deg")
        if abs(row["focal_ratio_err_pct"]) > RECOVERY_RATIO_PCT:
            misses.append(f"focal ratio {row['focal_ratio_err_pct']:+.3f} %")
    if row["coverage"] is not None and row["coverage"] > MAX_COVERAGE:
        misses.append(f"coverage {row['coverage']:.1f} sigma")
    return misses


def run_rows(work, name, init, reference):
    """The rows of one run (init, sre, epipolar), its calibrations by method and the initial
    calibration's LiDAR scale error. reference: the unchanged run's calibrations ("cals") and
    that scale error ("init_scale"), which the scale target compares with: on a perturbed
    session the initial calibration is wrong by the change itself."""
    run_dir = os.path.join(work, "runs", name)
    change = read_json(os.path.join(run_dir, "change.json"), "change")
    summary_path = os.path.join(run_dir, "eval", "summary.json")
    summary = read_json(summary_path, "eval summary") if os.path.exists(summary_path) else {}
    own_init_scale = lidar_fit(summary, "init")[1]
    init_scale = own_init_scale if name == "unchanged" else reference["init_scale"]
    rows, cals = [], {}
    for method in METHODS:
        row = {"run": name, "method": method, "change": change}
        if method == "init":
            cal, row["accepted"], row["wall_s"] = init, "(initial)", None
            ref = None
        else:
            cal, row["accepted"], row["wall_s"] = method_status(run_dir, method)
            ref = init if name == "unchanged" else reference["cals"].get(method)
        if cal is not None:
            row_figures(row, cal, ref, change, lidar_fit(summary, method), init_scale)
            cals[method] = cal
        rows.append(row)
    return rows, cals, own_init_scale


def run_order(runs_dir, name):
    """(place in bench_kitti.sh's set, change.json time): the table's row order."""
    path = os.path.join(runs_dir, name, "change.json")
    return read_json(path, "change").get("order", math.inf), os.path.getmtime(path)


def run_names(work):
    """The runs in bench_kitti.sh's order (unchanged first), else in the order they were made."""
    runs_dir = os.path.join(work, "runs")
    if not os.path.isdir(os.path.join(runs_dir, "unchanged")):
        raise InputError(f"{runs_dir}/unchanged: missing (the unchanged run is every recovery's reference)")
    others = [n for n in os.listdir(runs_dir) if n != "unchanged"
              and os.path.exists(os.path.join(runs_dir, n, "change.json"))]
    return ["unchanged"] + sorted(others, key=lambda n: run_order(runs_dir, n))


def table_rows(work):
    init = calibration(os.path.join(work, "cal", "calibration.json"))
    rows, reference = [], {}
    for name in run_names(work):
        r, cals, init_scale = run_rows(work, name, init, reference)
        if name == "unchanged":
            reference = {"cals": cals, "init_scale": init_scale}
        rows.extend(r)
    return rows


def fmt(v, spec):
    return "" if v is None else format(v, spec)


def change_text(c):
    r, p, y = c["right_rotation_deg"]
    parts = [f"{k} {v:+g}" for k, v in (("roll", r), ("pitch", p), ("yaw", y)) if v != 0]
    if c["right_focal_scale"] != 1:
        parts.append(f"f x{c['right_focal_scale']:g}")
    return ", ".join(parts) or "none"


def markdown(rows):
    head = ("| run | change | method | accepted | roll err deg | pitch err deg | yaw err deg | "
            "focal ratio err % | yaw vs LiDAR deg | f*B vs LiDAR % | coverage | targets | wall s |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        cov = "" if r.get("coverage") is None else f"{r['coverage']:.1f} ({r['coverage_of']})"
        misses = r.get("target_misses")
        targets = "" if misses is None else ("met" if not misses else "; ".join(misses))
        out.append("| " + " | ".join([
            r["run"], change_text(r["change"]), r["method"], r["accepted"],
            fmt(r.get("roll_err_deg"), "+.4f"), fmt(r.get("pitch_err_deg"), "+.4f"),
            fmt(r.get("yaw_err_deg"), "+.4f"), fmt(r.get("focal_ratio_err_pct"), "+.3f"),
            fmt(r.get("lidar_yaw_err_deg"), "+.4f"), fmt(r.get("lidar_scale_err_pct"), "+.2f"),
            cov, targets, fmt(r.get("wall_s"), ".0f")]) + " |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("work", help="bench/bench_kitti.sh's work folder")
    ap.add_argument("--json", help="write the rows as JSON here")
    a = ap.parse_args()
    try:
        rows = table_rows(a.work)
    except InputError as e:
        print(f"kitti_table: {e}", file=sys.stderr)
        return 2
    print("Unchanged run: the err columns are the move from the drive's calibration; perturbed runs: "
          "the change found (against the unchanged run of the same method) minus the known change.\n")
    print(markdown(rows))
    if a.json:
        doc = {"format": "stereocal-kitti-table/1", "work": os.path.abspath(a.work), "rows": rows}
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1)
        os.replace(tmp, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
