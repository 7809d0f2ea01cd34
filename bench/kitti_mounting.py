#!/usr/bin/python3
"""How much the mounting (imu -> velo -> cam0 -> rect) matters for the per-frame camera motion.

    bench/kitti_mounting.py DRIVE LIDAR_POSES.npy [--gap 5]

Camera motion per frame from the OXTS poses through rect_from_imu. Prints
- the lever arm (camera centre in the IMU frame) and, for the lever arm as calibrated, set to
  zero and moved by 0.1 m along each axis, the change of the per-frame camera translation (median
  and max, mm), of its direction (deg) and of the path length (%);
- for the mounting rotation turned by 0.5 deg about each camera axis, the change of the per-frame
  camera rotation's yaw (about the camera's y) and of the translation direction;
- the mounting rotation seen by the data: the rotation Q that best maps the LiDAR odometry's
  per-window rotation vectors (LIDAR_POSES.npy, through the calibrated velo_from_imu) onto the
  OXTS attitude's (Kabsch); its angle and the tilt of the vertical axis (the part a drive that
  mostly yaws can decide).
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402


def camera_steps(world_from_imu, rect_from_imu):
    """rect_k_from_rect_k+1 for every frame."""
    imu_from_rect = np.linalg.inv(rect_from_imu)
    return np.array([rect_from_imu @ np.linalg.inv(a) @ b @ imu_from_rect
                     for a, b in zip(world_from_imu[:-1], world_from_imu[1:])])


def angle_between(a, b):
    cos = np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def compare(name, ref, alt):
    dt = np.linalg.norm(alt[:, :3, 3] - ref[:, :3, 3], axis=1) * 1e3
    ddir = angle_between(alt[:, :3, 3], ref[:, :3, 3])
    yaw_ref = np.array([kd.rotation_vector(T[:3, :3])[1] for T in ref])
    yaw_alt = np.array([kd.rotation_vector(T[:3, :3])[1] for T in alt])
    dyaw = np.sum(np.abs(yaw_alt - yaw_ref)) / np.sum(np.abs(yaw_ref)) * 100
    dpath = (np.linalg.norm(alt[:, :3, 3], axis=1).sum() / np.linalg.norm(ref[:, :3, 3], axis=1).sum() - 1) * 100
    print(f"  {name:30s} |dt| median {np.median(dt):6.2f} max {dt.max():6.2f} mm; direction median "
          f"{np.median(ddir):6.3f} max {ddir.max():6.3f} deg; path {dpath:+.3f} %; yaw {dyaw:.3f} % of it")


def lever_arm_effects(att, rect_from_imu):
    ref = camera_steps(att, rect_from_imu)
    lever = np.linalg.inv(rect_from_imu)[:3, 3]
    print(f"lever arm (camera centre in imu, x fwd y left z up): {np.round(lever, 3)} m")
    print("change of the per-frame camera motion against the calibrated mounting:")
    for name, offset in (("lever arm zero", -lever), ("lever arm +0.1 m x (fwd)", [0.1, 0, 0]),
                         ("lever arm +0.1 m y (left)", [0, 0.1, 0]), ("lever arm +0.1 m z (up)", [0, 0, 0.1])):
        moved = rect_from_imu.copy()
        moved[:3, 3] -= moved[:3, :3] @ np.asarray(offset, float)  # camera centre moved by offset in imu
        compare(name, ref, camera_steps(att, moved))
    for axis, label in enumerate(("x (pitch)", "y (yaw)", "z (roll)")):
        turn = np.eye(4)
        turn[:3, :3] = cv2.Rodrigues(np.radians(0.5) * np.eye(3)[axis])[0]
        compare(f"mounting turned 0.5 deg {label}", ref, camera_steps(att, turn @ rect_from_imu))


def kabsch(a, b):
    """Rotation Q minimising sum |Q a_i - b_i|^2."""
    U, _, Vt = np.linalg.svd(b.T @ a)
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def mounting_from_data(att, lidar, velo_from_imu, gap):
    imu_from_velo = np.linalg.inv(velo_from_imu)
    starts = range(0, len(att) - gap, gap)
    a = np.array([kd.rotation_vector((imu_from_velo @ np.linalg.inv(lidar[s]) @ lidar[s + gap] @ velo_from_imu)[:3, :3])
                  for s in starts])
    b = np.array([kd.rotation_vector(att[s, :3, :3].T @ att[s + gap, :3, :3]) for s in starts])
    Q = kabsch(a, b)
    tilt = np.degrees(np.arccos(np.clip(Q[2, 2], -1, 1)))
    print(f"mounting seen by the data (LiDAR -> OXTS rotations, {len(a)} windows of {gap}): residual rotation "
          f"{kd.rotation_angle_deg(Q):.3f} deg, vertical-axis tilt {tilt:.3f} deg, rotation vector "
          f"{np.round(np.degrees(kd.rotation_vector(Q)), 3)} deg (imu x y z)")
    res = np.degrees(np.linalg.norm(a @ Q.T - b, axis=1))
    print(f"  per-window residual after Q: rms {np.sqrt(np.mean(res**2)):.4f} deg (before: "
          f"{np.sqrt(np.mean(np.degrees(np.linalg.norm(a - b, axis=1)) ** 2)):.4f} deg)")


def main():
    ap = kd.drive_parser(__doc__)
    ap.add_argument("--gap", type=int, default=5)
    args = ap.parse_args()
    rig, oxts, n, lidar = kd.read_drive(args)
    att = kd.oxts_poses(oxts)[:n]
    lever_arm_effects(att, rig["rect_from_imu"])
    mounting_from_data(att, lidar, rig["velo_from_imu"], args.gap)
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
