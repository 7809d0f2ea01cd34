#!/usr/bin/python3
"""bench/kitti_table.py on a hand-made work folder of bench/bench_kitti.sh.

The KITTI-layout fixture of the import-kitti tests (4 frames of 40 x 30 pixels) is too small for
selfcal to run, so the runs' files are written here: calibrations whose rotations are built with
SciPy (not the helper's own rotation code) from known angles, known focal ratios and sigmas, and
eval summaries with known LiDAR fits. The expected figures are the hand-chosen errors.
Exit 0 when all pass, 1 on a failure, 77 (CTest skip) when NumPy, SciPy, OpenCV or jsonschema
is missing.
"""
import json
import math
import os
import subprocess
import sys
import tempfile

try:
    import cv2  # noqa: F401  (kitti_table.py needs it)
    import jsonschema
    import numpy as np
    from scipy.spatial.transform import Rotation
except ImportError as e:
    print(f"SKIP: {e}")
    sys.exit(77)

SOURCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
TABLE = os.path.join(SOURCE, "bench", "kitti_table.py")
SCHEMA = os.path.join(SOURCE, "docs", "schemas", "kitti_table.schema.json")
FX = 700.0
FAILURES = []


def check(name, ok, detail=""):
    print(f"{'ok  ' if ok else 'FAIL'} {name} {detail}")
    if not ok:
        FAILURES.append(name)


def write(path, doc):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(doc, f) if not isinstance(doc, str) else f.write(doc)


def left_from_right(rpy_deg):
    """Ry(yaw) Rx(pitch) Rz(roll): intrinsic Y, X, Z."""
    roll, pitch, yaw = rpy_deg
    return Rotation.from_euler("YXZ", [yaw, pitch, roll], degrees=True)


def calibration(rotation, ratio, sigma_deg=None, accepted=True, reasons=(), epipolar=False, fx_sigma=0.7):
    """A calibration.json with left_from_right = rotation (a SciPy Rotation)."""
    rt = list(rotation.inv().as_rotvec()) + [-0.54, 0.0, 0.0]
    names = ["left.fx", "right.fx", "roll", "pitch", "yaw"] + (["right.focal_ratio"] if epipolar else [])
    sig = [fx_sigma, fx_sigma] + [math.radians(s) for s in (sigma_deg or (0.01, 0.01, 0.01))] + \
        ([0.0002] if epipolar else [])
    free = names[2:] if epipolar else names
    cov = np.diag(np.square(sig))
    if not epipolar:
        cov[0, 1] = cov[1, 0] = 0.5 * fx_sigma**2  # correlated focal lengths
    return {"right_from_left": {"rt": rt}, "left": {"intrinsics": [FX, FX, 600, 170]},
            "right": {"intrinsics": [FX * ratio, FX * ratio, 600, 170]}, "accepted": accepted,
            "acceptance": {"reasons": list(reasons)}, "observability": {"held_by_prior": []},
            "state": {"names": names, "values": [0.0] * len(names), "sigma": sig, "free": free,
                      "covariance": cov.tolist(), "covariance_names": names}}


def summary(fits):
    cals = {name: {"depth_vs_lidar": {"fit": {"ok": True, "yaw_error_deg": y, "depth_scale_error_pct": s}}}
            for name, (y, s) in fits.items()}
    return {"calibrations": cals}


def write_run(work, name, change, methods, fits, order):
    d = os.path.join(work, "runs", name)
    write(os.path.join(d, "change.json"), {"name": name, "right_rotation_deg": change[0],
                                           "right_focal_scale": change[1], "order": order})
    for method, (code, cal) in methods.items():
        write(os.path.join(d, f"{method}.exit"), f"{code}\n")
        write(os.path.join(d, f"{method}.wall_s"), "12.5\n")
        write(os.path.join(d, f"{method}.log"), "selfcal: error: too few stereo matches\n")
        if cal is not None:
            write(os.path.join(d, method, "calibration.json"), cal)
    write(os.path.join(d, "eval", "summary.json"), summary(fits))


def make_work(work):
    write(os.path.join(work, "cal", "calibration.json"), calibration(left_from_right((0, 0, 0)), 1.0))
    # Unchanged: SRE moves yaw by -0.12 deg; against LiDAR its yaw is 0.004 deg off (2 of its
    # 0.002 deg sigma), its f B scale -1.6 % (16 of its 0.1 % focal sigma); epipolar is not accepted.
    sre_rig = left_from_right((0.01, -0.02, -0.12))
    write_run(work, "unchanged", ([0, 0, 0], 1),
              {"sre": (0, calibration(sre_rig, 1.0005, (0.01, 0.01, 0.002))),
               "epipolar": (0, calibration(left_from_right((0, 0, -0.5)), 1.0004, accepted=False,
                                           reasons=["yaw moved 4.1 sigma"], epipolar=True))},
              {"init": (0.005, -0.3), "sre": (0.004, -1.6), "epipolar": (-0.5, -0.3)}, 0)
    # yaw 0.25 and focal x1.003: SRE finds the yaw 0.003 deg short and the ratio 0.02 % long, its
    # f B 0.8 % off the LiDAR (1 % focal sigma): beyond 0.5 % and further than the drive's
    # calibration on the unchanged session (-0.3 %), though nearer than the initial calibration
    # on this perturbed session (-7 %), which is not the reference; epipolar fails.
    # The found rig: the unchanged run's, turned by the known change, then by the error.
    found_rig = sre_rig * left_from_right((0, 0, 0.25)) * left_from_right((0, 0, -0.003))
    found = calibration(found_rig, 1.0005 * 1.003 * 1.0002, (0.01, 0.01, 0.002), fx_sigma=7.0)
    write_run(work, "combined", ([0, 0, 0.25], 1.003), {"sre": (0, found), "epipolar": (1, None)},
              {"init": (-0.245, -7.0), "sre": (0.001, -0.8)}, 7)
    # Made after "combined" but first in the bench's set: the rows follow the set; not run yet.
    write_run(work, "yaw0.05", ([0, 0, 0.05], 1), {}, {}, 1)


def run(*args):
    p = subprocess.run([sys.executable, TABLE, *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def test_table(work):
    out_json = os.path.join(work, "table.json")
    code, out, err = run(work, "--json", out_json)
    check("exit 0", code == 0, err)
    lines = [x for x in out.splitlines() if x.startswith("| ") and not x.startswith("| run")]
    keys = [tuple(c.strip() for c in x.split("|")[1:4:2]) for x in lines]
    expected = [(r, m) for r in ("unchanged", "yaw0.05", "combined") for m in ("init", "sre", "epipolar")]
    check("markdown rows", keys == expected, str(keys))
    doc = json.load(open(out_json))
    jsonschema.validate(doc, json.load(open(SCHEMA)))
    check("json validates", True)
    rows = {(r["run"], r["method"]): r for r in doc["rows"]}
    sre_u, sre_c = rows[("unchanged", "sre")], rows[("combined", "sre")]
    check("unchanged: move from init", abs(sre_u["yaw_err_deg"] + 0.12) < 1e-9 and
          abs(sre_u["pitch_err_deg"] + 0.02) < 1e-9, f"{sre_u['yaw_err_deg']}")
    check("unchanged: coverage from LiDAR scale", abs(sre_u["coverage"] - 16.0) < 1e-6 and
          sre_u["coverage_of"] == "LiDAR scale", f"{sre_u['coverage']} {sre_u['coverage_of']}")
    # LiDAR scale -1.6 % is beyond 0.5 % and further than init's -0.3 %.
    check("unchanged: targets missed", sre_u["target_misses"] == ["LiDAR scale -1.60 %", "coverage 16.0 sigma"],
          str(sre_u["target_misses"]))
    check("recovery yaw", abs(sre_c["yaw_err_deg"] + 0.003) < 1e-6, f"{sre_c['yaw_err_deg']}")
    check("recovery roll/pitch", abs(sre_c["roll_err_deg"]) < 1e-6 and abs(sre_c["pitch_err_deg"]) < 1e-6)
    check("recovery focal ratio", abs(sre_c["focal_ratio_err_pct"] - 0.02) < 1e-6,
          f"{sre_c['focal_ratio_err_pct']}")
    # yaw 0.003 deg over 0.002 deg; the ratio's sigma: var = 2 s^2 (1 - 0.5) / FX^2 -> 1 %,
    # 0.02 / 1; LiDAR scale 0.8 / 1, yaw 0.001 / 0.002.
    check("recovery coverage", abs(sre_c["coverage"] - 1.5) < 1e-6, f"{sre_c['coverage']} {sre_c['coverage_of']}")
    check("recovery targets: scale against the unchanged session's init",
          sre_c["target_misses"] == ["LiDAR scale -0.80 %"], str(sre_c["target_misses"]))
    check("not accepted with reason", rows[("unchanged", "epipolar")]["accepted"] == "no: yaw moved 4.1 sigma")
    check("failed run named", rows[("combined", "epipolar")]["accepted"].startswith("failed (exit 1): selfcal: error"))
    check("init row LiDAR", rows[("combined", "init")]["lidar_yaw_err_deg"] == -0.245)
    check("a run not made yet", rows[("yaw0.05", "sre")]["accepted"] == "not run")


def test_bad_input(work):
    path = os.path.join(work, "runs", "combined", "eval", "summary.json")
    write(path, "{not json")
    code, _, err = run(work)
    check("bad JSON: exit 2 naming the file", code == 2 and path in err, err.strip())
    code, _, err = run(os.path.join(work, "nowhere"))
    check("missing work folder: exit 2", code == 2 and "nowhere" in err, err.strip())


def main():
    with tempfile.TemporaryDirectory() as work:
        make_work(work)
        test_table(work)
        test_bad_input(work)
    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
