#!/usr/bin/env python3
"""LiDAR odometry of a KITTI raw drive with kiss-icp, one trajectory per variant.

    VENV/bin/python bench/kitti_lidar_odometry.py DRIVE OUTDIR [--voxel 1.0]

kiss-icp needs numpy 2, so this runs in a scratch venv of its own (`python3 -m venv VENV &&
VENV/bin/pip install kiss-icp==1.3.0`), never the project's venvs. Writes OUTDIR/lidar_<variant>.npy,
(N, 4, 4) velo0_from_velo per scan, for four variants: motion compensation (deskew, with the
per-point time from the azimuth as kiss-icp's own KITTI reader does) on / off, and kiss-icp's
KITTI vertical-angle correction on / off. Prints each variant's path length and the rotation angle
first to last scan, the two figures compared with the OXTS in kitti_rotation_check.py.
"""
import os
import sys

import numpy as np
from kiss_icp.config import load_config
from kiss_icp.kiss_icp import KissICP
from kiss_icp.pybind import kiss_icp_pybind

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402


def azimuth_time(points):
    """Per-point fraction of the scan (0..1, 0.5 looking forward), as kiss-icp's KITTI reader."""
    return 0.5 * (-np.arctan2(points[:, 1], points[:, 0]) / np.pi + 1.0)


def odometry(drive, count, voxel, deskew, correct):
    config = load_config(None)
    config.data.deskew = deskew
    config.mapping.voxel_size = voxel
    icp = KissICP(config)
    poses = []
    for k in range(count):
        points = kd.read_scan(drive, k)[:, :3].astype(np.float64)
        if correct:
            points = np.asarray(kiss_icp_pybind._correct_kitti_scan(kiss_icp_pybind._Vector3dVector(points)))
        icp.register_frame(points, azimuth_time(points) if deskew else np.array([]))
        poses.append(icp.last_pose.copy())
    return np.array(poses)


def main():
    ap = kd.drive_parser(__doc__, lidar_poses=False)
    ap.add_argument("outdir")
    ap.add_argument("--voxel", type=float, default=1.0)
    args = ap.parse_args()
    count = kd.frame_count(args.drive)
    os.makedirs(args.outdir, exist_ok=True)
    for deskew in (True, False):
        for correct in (True, False):
            name = f"lidar_{'deskew' if deskew else 'raw'}_{'corr' if correct else 'nocorr'}"
            poses = odometry(args.drive, count, args.voxel, deskew, correct)
            np.save(os.path.join(args.outdir, name + ".npy"), poses)
            path = np.sum(np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1))
            angle = kd.rotation_angle_deg(poses[0, :3, :3].T @ poses[-1, :3, :3])
            print(f"{name}: path {path:.2f} m, rotation first to last {angle:.3f} deg", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
