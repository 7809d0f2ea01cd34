#!/usr/bin/python3
"""Vertical disparity of a KITTI drive's own rectified pairs, and what in it decides an epipolar yaw.

    bench/kitti_vertical_disparity.py DRIVE [--step 1] [--bootstrap 2000]

Matches: Shi-Tomasi corners of the left image tracked into the right one with pyramidal
Lucas-Kanade, forward-backward error under 0.1 px, 0 < d < 200 px, |dv| < 2 px. With normalised
coordinates x_r = (u_r - cx) / f (right), y = (v - cy) / f, a small rotation (pitch wx, yaw wy,
roll wz) of the right camera and a right/left focal ratio 1 + k give the vertical disparity

    dv = v_r - v_l = f [ wx (1 + y^2) - wy x_r y - wz x_r + k y ]

(the epipolar self-calibration's state; docs/epipolar.md). Prints
- the residual pattern: median dv per image cell (px) and its spread;
- the least-squares fit of (pitch, yaw, roll, k), the formal 1-sigma from the residual scatter,
  the 1-sigma of a bootstrap over frames and the spread of per-frame fits, and the correlations
  of yaw with the other parameters;
- the yaw again with terms the epipolar solve holds: a vertical principal-point offset (constant),
  a vertical and a forward baseline component (dv proportional to d and to d y), and lens-model
  residuals (x^2, x^2 y, x^3 y), to show what else the x y pattern can be;
- the residual pattern after the (pitch, yaw, roll, k) fit.
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402

LK = dict(winSize=(15, 15), maxLevel=4, criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 0.005))


def stereo_matches(left, right):
    """(u_l, v_l, u_r, v_r) of left corners found in the right image."""
    p = cv2.goodFeaturesToTrack(left, 4000, 0.005, 5)
    q, st, _ = cv2.calcOpticalFlowPyrLK(left, right, p, None, **LK)
    back, st_b, _ = cv2.calcOpticalFlowPyrLK(right, left, q, None, **LK)
    p, q = p.reshape(-1, 2), q.reshape(-1, 2)
    fb = np.linalg.norm(back.reshape(-1, 2) - p, axis=1)
    d, dv = p[:, 0] - q[:, 0], q[:, 1] - p[:, 1]
    ok = (st.ravel() == 1) & (st_b.ravel() == 1) & (fb < 0.1) & (d > 0) & (d < 200) & (np.abs(dv) < 2)
    return np.c_[p[ok], q[ok]]


def design(m, K, extended):
    """Columns of dv (px) per unit of (pitch, yaw, roll, k[, cy offset px, ty/B, tz/B])."""
    f, cx, cy = K[0, 0], K[0, 2], K[1, 2]
    xr, y, d = (m[:, 2] - cx) / f, (m[:, 1] - cy) / f, m[:, 0] - m[:, 2]
    cols = [f * (1 + y**2), -f * xr * y, -f * xr, f * y]
    if extended:
        cols += [np.ones_like(y), -d, d * y, f * xr**2, f * xr**2 * y, f * xr**3 * y]
    return np.stack(cols, 1)


def fit(A, b):
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    res = b - A @ sol
    cov = np.linalg.inv(A.T @ A) * np.var(res)
    return sol, cov, res


def print_pattern(m, dv, shape, title, cols=6, rows=3):
    h, w = shape
    print(f"median {title} (px) per cell ({cols} x {rows}, top row first), {len(m)} matches:")
    for r in range(rows):
        cells = []
        for c in range(cols):
            sel = (m[:, 0] * cols // w == c) & (m[:, 1] * rows // h == r)
            cells.append(f"{np.median(dv[sel]):+6.3f}" if sel.sum() > 50 else "   -  ")
        print("   " + " ".join(cells))
    print(f"  all: median {np.median(dv):+.3f} px, robust spread (1.4826 MAD) "
          f"{1.4826 * np.median(np.abs(dv - np.median(dv))):.3f} px")


def print_fit(per_frame, K, draws):
    m = np.concatenate(per_frame)
    frame_of = np.concatenate([np.full(len(f), i) for i, f in enumerate(per_frame)])
    b = m[:, 3] - m[:, 1]
    names = ["pitch", "yaw", "roll", "focal ratio - 1"]
    sol, cov, res = fit(design(m, K, False), b)
    keep = np.abs(res) < 3 * 1.4826 * np.median(np.abs(res))
    m, b, frame_of = m[keep], b[keep], frame_of[keep]
    sol, cov, res = fit(design(m, K, False), b)
    rng = np.random.default_rng(4)
    groups = [np.where(frame_of == i)[0] for i in range(len(per_frame))]
    boots = []
    for _ in range(draws):
        idx = np.concatenate([groups[i] for i in rng.integers(0, len(groups), len(groups))])
        boots.append(np.linalg.lstsq(design(m[idx], K, False), b[idx], rcond=None)[0])
    frames = np.array([np.linalg.lstsq(design(m[g], K, False), b[g], rcond=None)[0] for g in groups if len(g) > 100])
    boots = np.array(boots)
    corr = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
    print(f"fit of {len(m)} matches (3-sigma inliers), residual rms {res.std():.3f} px:")
    for i, name in enumerate(names):
        to_deg = 100 if i == 3 else np.degrees(1)  # the focal ratio in percent, angles in degrees
        unit = " %" if i == 3 else " deg"
        print(f"  {name:16s} {sol[i] * to_deg:+.4f}{unit}  formal {np.sqrt(cov[i, i]) * to_deg:.4f}  bootstrap over "
              f"frames {boots[:, i].std() * to_deg:.4f}  per-frame fits: spread {frames[:, i].std() * to_deg:.4f}"
              f" / sqrt({len(frames)}) = {frames[:, i].std() * to_deg / np.sqrt(len(frames)):.4f}")
    print("  correlation of yaw with pitch, roll, focal ratio: " + ", ".join(f"{corr[1, j]:+.3f}" for j in (0, 2, 3)))
    ext, ext_cov, _ = fit(design(m, K, True), b)
    ext_sigma = np.degrees(np.sqrt(ext_cov[1, 1]))
    print(f"  with cy offset, ty/B, tz/B and lens-like x^2, x^2 y, x^3 y terms also free: yaw {np.degrees(ext[1]):+.4f}"
          f" +- {ext_sigma:.4f} deg;"
          f" cy offset {ext[4]:+.3f} px, ty/B {ext[5]:+.5f}, tz/B {ext[6]:+.5f};"
          f" x^2 {ext[7]:+.5f}, x^2 y {ext[8]:+.5f}, x^3 y {ext[9]:+.5f}; corr(yaw, x^3 y)"
          f" {ext_cov[1, 9] / np.sqrt(ext_cov[1, 1] * ext_cov[9, 9]):+.3f}")
    return m, res


def main():
    ap = kd.drive_parser(__doc__, lidar_poses=False)
    ap.add_argument("--step", type=int, default=1)
    ap.add_argument("--bootstrap", type=int, default=2000)
    args = ap.parse_args()
    rig, n = kd.read_rig(args.drive), kd.frame_count(args.drive)
    per_frame, shape = [], None
    for k in range(0, n, args.step):
        left = cv2.imread(kd.image_path(args.drive, 0, k), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(kd.image_path(args.drive, 1, k), cv2.IMREAD_GRAYSCALE)
        per_frame.append(stereo_matches(left, right))
        shape = left.shape
    m = np.concatenate(per_frame)
    print_pattern(m, m[:, 3] - m[:, 1], shape, "vertical disparity")
    m, res = print_fit(per_frame, rig["K"], args.bootstrap)
    print_pattern(m, res, shape, "residual of the (pitch, yaw, roll, k) fit")
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
