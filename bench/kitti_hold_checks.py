#!/usr/bin/python3
"""What the vertical disparity of a KITTI drive can decide: the structured residual beyond the
epipolar model (the systematic floor), each coordinate's systematic sigma at that floor, and the
consistency of the estimates over complementary halves of the matches.

    bench/kitti_hold_checks.py DRIVE [--step 2]

Matches and model as bench/kitti_vertical_disparity.py (dv = f [wx (1 + y^2) - wy x_r y - wz x_r
+ k y], least squares, 3-sigma inliers). Prints
- the RMS of the residuals' smooth structure beyond the model: a polynomial field of degree 2, 3,
  4 in the normalised left coordinates fitted with the model's span projected out, less the share
  of noise (what selfcal/uncertainty.h StructuredResidualRms computes);
- per coordinate the RMS of its pattern orthogonal to the others and its systematic sigma
  e / RMS (Cauchy-Schwarz: the largest move a residual error of RMS e can cause) at e = 0.01 px,
  the option's floor per keypoint x sqrt 2, and at the measured floor;
- per split (first / second half of the frames, left / right and top / bottom image halves) the
  difference of each coordinate's estimates and its size in 1-sigmas of the difference, without a
  floor, at the option's floor and at the measured one.
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402
import kitti_vertical_disparity as kv  # noqa: E402

NAMES = ["pitch", "yaw", "roll", "focal ratio"]
UNITS = [np.degrees(1)] * 3 + [100]  # degrees, percent


def matches(drive, step):
    rig, n = kd.read_rig(drive), kd.frame_count(drive)
    per = []
    for k in range(0, n, step):
        left = cv2.imread(kd.image_path(drive, 0, k), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(kd.image_path(drive, 1, k), cv2.IMREAD_GRAYSCALE)
        per.append(kv.stereo_matches(left, right))
    m = np.concatenate(per)
    frame = np.concatenate([np.full(len(p), i) for i, p in enumerate(per)])
    return rig["K"], m, frame


def structured_rms(A, res, x, y, degree):
    field = np.stack([x**i * y**j for i in range(degree + 1) for j in range(degree + 1 - i)], 1)
    q, _ = np.linalg.qr(A)
    beyond = field - q @ (q.T @ field)
    u, s, _ = np.linalg.svd(beyond, full_matrices=False)
    u = u[:, s > 1e-8 * s[0]]
    fit = u @ (u.T @ res)
    noise = np.sum((res - fit) ** 2) / (len(res) - u.shape[1] - A.shape[1])
    return np.sqrt(max(0.0, (fit @ fit - u.shape[1] * noise) / len(res))), u.shape[1]


def subset(A, b, sel, e):
    sol, cov, _ = kv.fit(A[sel], b[sel])
    H = A[sel].T @ A[sel]
    Hi = np.linalg.inv(H)
    sys_ = np.array([e * np.sqrt(sel.sum()) * np.sqrt(Hi[i] @ H @ Hi[i]) for i in range(4)])
    return sol, np.sqrt(np.diag(cov)), sys_


def main():
    ap = kd.drive_parser(__doc__, lidar_poses=False)
    ap.add_argument("--step", type=int, default=2)
    args = ap.parse_args()
    K, m, frame = matches(args.drive, args.step)
    f, cx, cy = K[0, 0], K[0, 2], K[1, 2]
    b, A = m[:, 3] - m[:, 1], kv.design(m, K, False)
    _, _, res = kv.fit(A, b)
    keep = np.abs(res) < 3 * 1.4826 * np.median(np.abs(res))
    m, b, frame, A = m[keep], b[keep], frame[keep], A[keep]
    sol, _, res = kv.fit(A, b)
    x, y = (m[:, 0] - cx) / f, (m[:, 1] - cy) / f
    print(f"{len(m)} matches, yaw {np.degrees(sol[1]):+.4f} deg, residual rms {res.std():.3f} px")
    floors = {}
    for degree in (2, 3, 4):
        floors[degree], k = structured_rms(A, res, x, y, degree)
        print(f"  structured residual beyond the model, degree {degree} ({k} terms): {floors[degree]:.4f} px")
    measured = floors[3]
    for i, name in enumerate(NAMES):
        others, _ = np.linalg.qr(np.delete(A, i, 1))
        a = A[:, i] - others @ (others.T @ A[:, i])
        rms = np.sqrt(np.mean(a**2))
        print(f"  {name}: pattern {rms:.1f} px per unit; systematic sigma at 0.014 / {measured:.3f} px:"
              f" {0.014 / rms * UNITS[i]:.4f} / {measured / rms * UNITS[i]:.4f}")
    splits = {"frames": frame <= np.median(frame), "left/right": x < np.median(x), "top/bottom": y < np.median(y)}
    for e in (0.0, 0.01 * np.sqrt(2), measured):
        print(f"splits, floor {e:.3f} px (difference, in sigmas of it):")
        for name, sel in splits.items():
            (a, sa, ya), (c, sc, yc) = subset(A, b, sel, e), subset(A, b, ~sel, e)
            z = np.abs(a - c) / np.sqrt(sa**2 + sc**2 + ya**2 + yc**2)
            print(f"  {name:11s} " + "  ".join(f"{NAMES[i]} {(a[i] - c[i]) * UNITS[i]:+.4f} ({z[i]:.1f})" for i in range(4)))
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
