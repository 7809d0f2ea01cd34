#!/usr/bin/python3
"""What keeping the reference instead of a self-calibration costs in depth (docs/nightly.md
"Health"), the one home of that computation: the nightly record (make_index.py), eval's
summary.json (`stereocal eval` runs this script) and the session report (make_report.py) use it.

    health.py summary SUMMARY.json   adds "health": {CAL: {...}} to eval's summary.json for each
                                     calibration (but reference and truth) whose CALDIR has a
                                     calibration.json with a state, against the reference

Runs under Debian's /usr/bin/python3 (numpy, python3-mrcal). Exit 0 ok, 2 input invalid.
"""
import json
import math
import os
import sys

import numpy as np


def rig_angles_deg(caldir):
    """Relative roll, pitch, yaw of a CALDIR's right camera, degrees (docs/conventions.md:
    left_from_right = Ry(yaw) Rx(pitch) Rz(roll)), and its fx, fy per camera."""
    import mrcal  # deferred: only `record` needs it
    from rig_geometry import roll_pitch_yaw_deg

    left = mrcal.cameramodel(os.path.join(caldir, "left.cameramodel"))
    right = mrcal.cameramodel(os.path.join(caldir, "right.cameramodel"))
    # In a CALDIR the reference is the left camera, so right's extrinsics are rt_right_left.
    rt_right_left = right.extrinsics_rt_fromref()
    rt_left = left.extrinsics_rt_fromref()
    rt_right_left = mrcal.compose_rt(rt_right_left, mrcal.invert_rt(rt_left))
    fl = left.intrinsics()[1][:2]
    fr = right.intrinsics()[1][:2]
    return {
        **roll_pitch_yaw_deg(rt_right_left),
        "f_left_px": float(np.mean(fl)),
        "f_right_px": float(np.mean(fr)),
    }


def rig_change(a, b):
    """b relative to a: angle differences in degrees, focal changes in percent."""
    return {
        "yaw_change_deg": b["yaw_deg"] - a["yaw_deg"],
        "pitch_change_deg": b["pitch_deg"] - a["pitch_deg"],
        "roll_change_deg": b["roll_deg"] - a["roll_deg"],
        "focal_change_left_pct": (b["f_left_px"] / a["f_left_px"] - 1) * 100,
        "focal_change_right_pct": (b["f_right_px"] / a["f_right_px"] - 1) * 100,
    }




HEALTH_RANGES_M = [10, 25, 50, 100, 200]
FOCALS = ["left.fx", "left.fy", "right.fx", "right.fy"]


def common_focal_scale_sigma(state):
    """1-sigma of the mean relative change of the four focal lengths, from the covariance when
    it has them (else their sigmas, taken as independent)."""
    names, values = state.get("names") or [], state.get("values") or []
    if not all(f in names for f in FOCALS):
        return None
    grad = np.array([0.25 / values[names.index(f)] for f in FOCALS])
    cov_names = state.get("covariance_names") or []
    cov = state.get("covariance")
    if cov and all(f in cov_names for f in FOCALS):
        idx = [cov_names.index(f) for f in FOCALS]
        c = np.array([[cov[i][j] if cov[i][j] is not None else 0.0 for j in idx] for i in idx])
    else:
        sig = state.get("sigma") or []
        c = np.diag([(sig[names.index(f)] or 0.0) ** 2 for f in FOCALS])
    return float(math.sqrt(max(0.0, grad @ c @ grad)))


def depth_health(metrics, info, accepted):
    """What keeping the reference instead of selfcal's calibration costs in depth at
    HEALTH_RANGES_M, from selfcal's change and its 1-sigma (calibration.json state): a yaw error
    dpsi shifts the disparity by f dpsi, so the depth by Z^2 f dpsi / (f B) = Z^2 dpsi / B; a
    common focal scale error s scales every depth by s, so Z s."""
    state = info.get("state") or {}
    names, sigma = state.get("names") or [], state.get("sigma") or []
    baseline = state.get("baseline_m")
    if "yaw" not in names or not baseline or "yaw_change_deg" not in metrics:
        return None
    dpsi = math.radians(metrics["yaw_change_deg"])
    sigma_psi = sigma[names.index("yaw")] or 0.0
    scale = (metrics["focal_change_left_pct"] + metrics["focal_change_right_pct"]) / 200
    sigma_scale = common_focal_scale_sigma(state) or 0.0
    zs = HEALTH_RANGES_M
    return {"accepted": accepted, "baseline_m": baseline, "yaw_change_rad": dpsi,
            "yaw_sigma_rad": sigma_psi, "focal_scale_change": scale, "focal_scale_sigma": sigma_scale,
            "ranges_m": zs,
            "depth_error_yaw_m": [z * z * abs(dpsi) / baseline for z in zs],
            "depth_error_yaw_sigma_m": [z * z * sigma_psi / baseline for z in zs],
            "depth_error_focal_m": [z * abs(scale) for z in zs],
            "depth_error_focal_sigma_m": [z * sigma_scale for z in zs]}


def keep_reference_error_m(health, z):
    """(depth error, its 1-sigma) of keeping the reference at range z: the rotation and focal
    parts added (their signs depend on the scene side; the sum is the bound), sigmas in
    quadrature."""
    yaw = z * z * abs(health["yaw_change_rad"]) / health["baseline_m"]
    focal = z * abs(health["focal_scale_change"])
    sigma = math.hypot(z * z * health["yaw_sigma_rad"] / health["baseline_m"], z * health["focal_scale_sigma"])
    return yaw + focal, sigma


def accepted_flag(info):
    # `accepted` is written by newer selfcal versions only; absent means "not judged".
    return info["accepted"] if isinstance(info.get("accepted"), bool) else None


def read_json_or_none(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def caldir_health(reference_dir, caldir):
    """The health of CALDIR against the reference CALDIR (None without a calibration.json state)."""
    info = read_json_or_none(os.path.join(caldir, "calibration.json")) or {}
    change = rig_change(rig_angles_deg(reference_dir), rig_angles_deg(caldir))
    return depth_health(change, info, accepted_flag(info))


def add_to_summary(path):
    """Adds the health of each self-calibration in an eval summary.json (rewritten temp + rename)."""
    try:
        with open(path) as f:
            summary = json.load(f)
        cals = summary["calibrations"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"{path}: not an eval summary.json ({e})", file=sys.stderr)
        return 2
    health = {}
    if "reference" in cals:
        for name, c in sorted(cals.items()):
            if name in ("reference", "truth"):
                continue
            h = caldir_health(cals["reference"]["dir"], c["dir"])
            if h is not None:
                health[name] = h
    summary["health"] = health
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    os.replace(tmp, path)
    return 0


def main(argv):
    if len(argv) != 2 or argv[0] != "summary":
        print(__doc__, file=sys.stderr)
        return 2
    return add_to_summary(argv[1])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
