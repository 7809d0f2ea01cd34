#!/usr/bin/python3
"""Per-frame disparity offset of a KITTI drive's rectified pairs against the LiDAR, and timing.

    bench/kitti_stereo_offsets.py DRIVE LIDAR_POSES.npy [--step 1]

Per frame: the Velodyne scan, motion-compensated to the trigger (bench/kitti_lidar_edges.py's
deskew, motion from LIDAR_POSES.npy), projected with P_rect_00 gives the disparity f B / Z at its
pixels (5-40 m); OpenCV SGBM of the pair is sampled there; d_sgbm - d_lidar = a + b d_lidar + c x^2
by least squares (3-sigma clipped), x = (u - cx) / f. A right-camera yaw psi shifts every
disparity by f psi, so a is the frame's yaw (a / f) and b its depth scale; c is a horizontal
disparity error growing to the image sides (what a lens residual of the rectification would also
put there). Prints the drive's medians of a (yaw), b and c and their spread over frames, and the
regression of a on f w dt, with w the yaw rate (OXTS wu) and dt the right camera's timestamp
minus the left's: if the cameras really exposed dt apart, the right one turned by w dt in between
and a would follow f w dt with slope +-1; slope 0 means the timestamp difference is logging
jitter, not exposure.
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402
from kitti_lidar_edges import deskew  # noqa: E402

SGBM = dict(minDisparity=0, numDisparities=128, blockSize=5, P1=8 * 25, P2=32 * 25, uniquenessRatio=10,
            speckleWindowSize=100, speckleRange=2, mode=cv2.STEREO_SGBM_MODE_HH)


def lidar_disparity(rig, points, shape):
    X = points @ rig["rect_from_velo"][:3, :3].T + rig["rect_from_velo"][:3, 3]
    X = X[(X[:, 2] > 5.0) & (X[:, 2] < 40.0)]
    uv = X @ rig["K"].T
    u, v = np.rint(uv[:, 0] / uv[:, 2]).astype(int), np.rint(uv[:, 1] / uv[:, 2]).astype(int)
    ok = (u >= 0) & (u < shape[1]) & (v >= 0) & (v < shape[0])
    return u[ok], v[ok], rig["K"][0, 0] * rig["baseline_m"] / X[ok, 2]


def frame_offset(rig, left, right, points):
    """(a px, b, c px) of d_sgbm - d_lidar = a + b d_lidar + c x^2 for one frame, x = (u - cx) / f."""
    disp = cv2.StereoSGBM_create(**SGBM).compute(left, right).astype(np.float32) / 16.0
    u, v, d_lidar = lidar_disparity(rig, points, left.shape)
    d = disp[v, u]
    ok = d > 0
    x = (u[ok] - rig["K"][0, 2]) / rig["K"][0, 0]
    A, r = np.c_[np.ones(ok.sum()), d_lidar[ok], x**2], d[ok] - d_lidar[ok]
    keep = np.ones(len(r), bool)
    for _ in range(3):
        sol = np.linalg.lstsq(A[keep], r[keep], rcond=None)[0]
        res = r - A @ sol
        keep = np.abs(res) < 3 * 1.4826 * np.median(np.abs(res[keep]))
    return sol


def main():
    ap = kd.drive_parser(__doc__)
    ap.add_argument("--step", type=int, default=1)
    args = ap.parse_args()
    rig, oxts, n, poses = kd.read_drive(args)
    dt = (kd.read_timestamps(os.path.join(args.drive, "image_01", "timestamps.txt"))
          - kd.read_timestamps(os.path.join(args.drive, "image_00", "timestamps.txt")))
    frames = list(range(0, n - 1, args.step))
    ab = []
    for k in frames:
        points = deskew(kd.read_scan(args.drive, k)[:, :3].astype(np.float64),
                        np.linalg.inv(poses[k]) @ poses[k + 1], 1)
        left, right = (cv2.imread(kd.image_path(args.drive, c, k), cv2.IMREAD_GRAYSCALE) for c in (0, 1))
        ab.append(frame_offset(rig, left, right, points))
    ab, f = np.array(ab), rig["K"][0, 0]
    a, b, c = ab[:, 0], ab[:, 1], ab[:, 2]
    print(f"{len(frames)} frames: offset a median {np.median(a):+.3f} px (yaw {np.degrees(np.median(a) / f):+.4f} deg),"
          f" spread {a.std():.3f} px; scale b median {np.median(b):+.4f}, spread {b.std():.4f};"
          f" x^2 term c median {np.median(c):+.3f} px, spread {c.std():.3f} px")
    expected = f * oxts["wu"][frames] * dt[frames]
    (slope, icpt), cov = np.polyfit(expected, a, 1, cov=True)
    print(f"f w dt over the frames: {expected.min():+.3f}..{expected.max():+.3f} px (std {expected.std():.3f});"
          f" a = {icpt:+.3f} + ({slope:+.3f} +- {np.sqrt(cov[0, 0]):.3f}) f w dt,"
          f" correlation {np.corrcoef(expected, a)[0, 1]:+.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
