#!/usr/bin/python3
"""Stereo disparity of an imported KITTI session against its lidar0 depth maps (docs/kitti.md).

For a few frames: OpenCV SGBM on the stored (rectified) pair, and at every lidar0 pixel the
disparity the LiDAR implies for the session's rectified calibration, d = fx * B / z. Prints the
median and the median absolute value of (SGBM - LiDAR) per frame and over all. A yaw error
delta of the right camera shifts every disparity by about fx * delta, so this says whether a
rectified calibration agrees with the LiDAR, independently of selfcal.

    /usr/bin/python3 bench/kitti_disparity_vs_lidar.py SESSION [--frames N] [--max-depth-m 40]

Runs under Debian's python3 (numpy, python3-opencv). A quick look, not a metric of eval.
"""
import argparse
import csv
import os
import sys

import cv2
import numpy as np


def read_list(path):
    with open(path) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    return [(int(r[0]), os.path.join(os.path.dirname(path), "data", r[1].strip())) for r in rows]


def session_baseline_m(session):
    # session.yaml's nominal baseline; import-kitti writes the rectified pair's (P_rect).
    with open(os.path.join(session, "session.yaml")) as f:
        for line in f:
            if line.startswith("baseline_m:"):
                return float(line.split(":", 1)[1])
    sys.exit(f"{session}/session.yaml: no baseline_m")


def frame_residuals(left, right, depth_png, fx, baseline_m, max_depth_m):
    sgbm = cv2.StereoSGBM_create(minDisparity=0, numDisparities=128, blockSize=5,
                                 P1=8 * 25, P2=32 * 25, uniquenessRatio=10,
                                 mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    disparity = sgbm.compute(left, right).astype(np.float32) / 16.0
    z = cv2.imread(depth_png, cv2.IMREAD_UNCHANGED).astype(np.float32) / 256.0
    valid = (z > 0) & (z < max_depth_m) & (disparity > 0)
    return disparity[valid] - fx * baseline_m / z[valid]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("session")
    ap.add_argument("--fx", type=float, default=721.5377, help="rectified fx (KITTI 09_26: 721.5377)")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--max-depth-m", type=float, default=40.0)
    a = ap.parse_args()
    baseline_m = session_baseline_m(a.session)
    left = read_list(os.path.join(a.session, "cam0", "data.csv"))
    right = read_list(os.path.join(a.session, "cam1", "data.csv"))
    lidar = dict(read_list(os.path.join(a.session, "lidar0", "data.csv")))
    picks = np.linspace(0, len(left) - 1, a.frames).round().astype(int)
    all_r = []
    for i in picks:
        t, lpath = left[i]
        l_img = cv2.imread(lpath, cv2.IMREAD_GRAYSCALE)
        r_img = cv2.imread(right[i][1], cv2.IMREAD_GRAYSCALE)
        r = frame_residuals(l_img, r_img, lidar[t], a.fx, baseline_m, a.max_depth_m)
        all_r.append(r)
        print(f"frame {i}: {r.size} lidar pixels, SGBM - LiDAR disparity median {np.median(r):+.3f}"
              f" px, median |.| {np.median(np.abs(r)):.3f} px")
    r = np.concatenate(all_r)
    print(f"all: {r.size} pixels, median {np.median(r):+.3f} px, median |.| "
          f"{np.median(np.abs(r)):.3f} px")


if __name__ == "__main__":
    main()
