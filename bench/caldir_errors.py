#!/usr/bin/python3
"""Errors of a CALDIR against a simulated session's truth (used by the bench scripts).

    bench/caldir_errors.py CALDIR TRUTH_DIR [--label TEXT] [--json FILE]

Compares with mrcal's Python API (an independent implementation of projection and of the
projection difference), so the figures do not rest on stereocal's own evaluation code:
  - per camera: fx, fy error [%], cx, cy error [px], k3 error, median / max projection difference
    over the imager (mrcal.projection_diff, intrinsics only, 60-point grid);
  - the right camera's rotation relative to the left: total angle and roll / pitch / yaw as in
    docs/conventions.md (error rotation R_est * R_true^T of right_from_left, about the right
    camera's z / x / y axes, 2 degrees from the left's), and, where calibration.json has 1-sigma for the rotation, the
    error in sigmas;
  - baseline length error [mm];
  - for a selfcal CALDIR (calibration.json 'state' in selfcal's parameters: left.fx ..., roll,
    pitch, yaw of left_from_right = Ry(yaw) Rx(pitch) Rz(roll), ty, tz), every free parameter's
    error in units of its reported 1-sigma and the largest of them ("max |err|/sigma").
Prints one line per camera and one for the rig; --json writes the same figures as JSON.
"""
import argparse
import json
import os
import sys

import numpy as np
import mrcal


def rig_rotation_rt(left, right):
    """right_from_left as an Rt (4x3) from two mrcal models."""
    return mrcal.compose_Rt(right.extrinsics_Rt_fromref(), left.extrinsics_Rt_toref())


def selfcal_nsigma(calibration_json, tru):
    """Error / reported 1-sigma of each free parameter of a selfcal calibration.json."""
    st = json.load(open(calibration_json)).get("state", {})
    if "yaw" not in st.get("names", []):
        return {}
    truth = {}
    for cam, m in zip(("left", "right"), tru):
        for n, v in zip(("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"), m.intrinsics()[1]):
            truth[f"{cam}.{n}"] = v
    Rt = rig_rotation_rt(*tru)
    R = Rt[:3].T                    # left_from_right
    c = -R @ Rt[3]                  # right camera centre in the left frame
    # left_from_right = Ry(yaw) Rx(pitch) Rz(roll): R[0,2] = cos(p) sin(y), R[2,2] = cos(p) cos(y),
    # R[1,2] = -sin(p), R[1,0] = cos(p) sin(r), R[1,1] = cos(p) cos(r).
    truth["yaw"] = np.arctan2(R[0, 2], R[2, 2])
    truth["pitch"] = np.arcsin(-R[1, 2])
    truth["roll"] = np.arctan2(R[1, 0], R[1, 1])
    truth["ty"], truth["tz"] = c[1], c[2]
    truth["right.focal_ratio"] = truth["right.fy"] / truth["left.fy"]  # epipolar selfcal
    # The estimated parameters only: a parameter the method holds (the epipolar method's left
    # camera and distortion) carries the initial calibration's sigma, which is that
    # calibration's coverage, not this one's.
    free = set(st.get("free") or st["names"])
    if "right.focal_ratio" in free:  # epipolar: right.fx, fy follow from the ratio
        free |= {"right.fx", "right.fy"}
    out = {}
    for n, v, s in zip(st["names"], st["values"], st["sigma"]):
        if s > 0 and n in truth and n in free:
            out[n] = float((v - truth[n]) / s)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("caldir")
    ap.add_argument("truth")
    ap.add_argument("--label", default="")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    try:
        est = [mrcal.cameramodel(os.path.join(a.caldir, f"{n}.cameramodel")) for n in ("left", "right")]
        tru = [mrcal.cameramodel(os.path.join(a.truth, f"{n}.cameramodel")) for n in ("left", "right")]
    except Exception as e:  # a bench script: name the file and stop
        print(f"caldir_errors: {e}", file=sys.stderr)
        return 2
    out = {"label": a.label, "cameras": {}}
    for name, e, t in zip(("left", "right"), est, tru):
        ie, it = e.intrinsics()[1], t.intrinsics()[1]
        diff = mrcal.projection_diff((e, t), gridn_width=60, use_uncertainties=False)[0]
        # The same with the implied rotation fitted over the whole imager (focus radius larger
        # than the image) instead of mrcal's default focus region (min(width, height) / 6).
        W, H = t.imagersize()
        diff_all = mrcal.projection_diff((e, t), gridn_width=60, use_uncertainties=False,
                                         focus_radius=2 * max(W, H))[0]
        k3e = float(ie[8] - it[8]) if len(ie) > 8 and len(it) > 8 else float("nan")
        out["cameras"][name] = {
            "fx_err_pct": 100 * (ie[0] / it[0] - 1), "fy_err_pct": 100 * (ie[1] / it[1] - 1),
            "cx_err_px": float(ie[2] - it[2]), "cy_err_px": float(ie[3] - it[3]), "k3_err": k3e,
            "proj_diff_median_px": float(np.median(diff)), "proj_diff_max_px": float(np.max(diff)),
            "proj_diff_imager_median_px": float(np.median(diff_all))}
    Re, Rt = rig_rotation_rt(*est), rig_rotation_rt(*tru)
    dR = Re[:3] @ Rt[:3].T
    ang = float(np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))))
    # Small error rotation as a rotation vector in the right camera's axes: x = pitch, y = yaw,
    # z = roll (the optical axis), the convention of docs/conventions.md.
    r = np.degrees(mrcal.r_from_R(dR))
    rig = {"rotation_err_deg": ang, "roll_err_deg": float(r[2]), "pitch_err_deg": float(r[0]),
           "yaw_err_deg": float(r[1]),
           "baseline_err_mm": float(1000 * (np.linalg.norm(Re[3]) - np.linalg.norm(Rt[3]))),
           "translation_err_mm": float(1000 * np.linalg.norm(Re[3] - Rt[3])),
           # right/left focal ratio (fy), what stereo coplanarity sees of the focal lengths
           "focal_ratio_err_pct": float(100 * ((est[1].intrinsics()[1][1] / est[0].intrinsics()[1][1]) /
                                               (tru[1].intrinsics()[1][1] / tru[0].intrinsics()[1][1]) - 1))}
    cj = os.path.join(a.caldir, "calibration.json")
    if os.path.exists(cj):
        st = json.load(open(cj)).get("state", {})
        names, sig = st.get("names", []), st.get("sigma", [])
        s = dict(zip(names, sig))
        if all(f"right_from_left.r{c}" in s for c in "xyz"):
            srot = np.degrees(np.array([s[f"right_from_left.r{c}"] for c in "xyz"]))
            rig["rotation_sigma_deg"] = float(np.linalg.norm(srot))
    out["rig"] = rig
    out["nsigma"] = selfcal_nsigma(cj, tru) if os.path.exists(cj) else {}
    for name, c in out["cameras"].items():
        print(f"{a.label}{name}: fx {c['fx_err_pct']:+.3f} %, fy {c['fy_err_pct']:+.3f} %, "
              f"cx {c['cx_err_px']:+.2f} px, cy {c['cy_err_px']:+.2f} px, k3 {c['k3_err']:+.4f}, "
              f"median proj. diff {c['proj_diff_median_px']:.3f} px (max {c['proj_diff_max_px']:.2f})")
    sig = f" (1-sigma {rig['rotation_sigma_deg']:.4f})" if "rotation_sigma_deg" in rig else ""
    print(f"{a.label}rig: rotation {ang:.4f} deg{sig}: roll {rig['roll_err_deg']:+.4f}, pitch "
          f"{rig['pitch_err_deg']:+.4f}, yaw {rig['yaw_err_deg']:+.4f} deg; baseline "
          f"{rig['baseline_err_mm']:+.3f} mm, translation {rig['translation_err_mm']:.3f} mm")
    if out["nsigma"]:
        worst = max(out["nsigma"].items(), key=lambda kv: abs(kv[1]))
        print(f"{a.label}max |err|/sigma {abs(worst[1]):.2f} ({worst[0]}); " +
              ", ".join(f"{n} {v:+.2f}" for n, v in out["nsigma"].items()))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
