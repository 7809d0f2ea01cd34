#!/usr/bin/python3
"""Horizontal angular scale of the rectified left images against the LiDAR, from edges.

    bench/kitti_lidar_edges.py DRIVE LIDAR_POSES.npy [--step 3] [--no-deskew] [--bootstrap 1000]

For every STEP-th frame the Velodyne scan is motion-compensated to the camera trigger (the scan
faces forward then; per-point time from the azimuth, the motion from the LiDAR odometry
LIDAR_POSES.npy of bench/kitti_lidar_odometry.py), its depth discontinuities (foreground point of
a range jump between neighbours of one laser ring) are projected with P_rect_00, and scored
against the distance transform of the image's Canny edges. The projection is then scaled about
the principal point, u' = cx + s (u - cx) + du; the (s, du) of the lowest mean truncated edge
distance says by how much the images' angular focal differs from P_rect_00's (s = f_images /
721.54) and how far the LiDAR-camera yaw is off (du / f). 1-sigma by a bootstrap over frames.
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402

SCALES = np.arange(0.975, 1.0251, 0.0005)
SHIFTS = np.arange(-4.0, 4.01, 0.25)
TRUNCATE_PX = 4.0


def deskew(points, delta, spin):
    """Points at their capture time -> the trigger (forward-facing) time, constant velocity.

    delta is velo_k_from_velo_k+1 over one scan period; a point at azimuth a was captured a / 2pi
    of a period before the forward-facing instant (the head turns clockwise seen from above).
    """
    tau = -spin * np.arctan2(points[:, 1], points[:, 0]) / (2 * np.pi)
    rv, t = kd.rotation_vector(delta[:3, :3]), delta[:3, 3]
    out = np.empty_like(points)
    for i in range(0, len(points), 20000):
        sl = slice(i, i + 20000)
        R = np.array([cv2.Rodrigues(tau_i * rv)[0] for tau_i in tau[sl]])
        out[sl] = np.einsum("nij,nj->ni", R, points[sl]) + tau[sl, None] * t
    return out


def depth_edges(points):
    """Foreground points of range jumps between neighbours of one ring (KITTI stores ring by ring,
    each ring starting looking forward with the azimuth increasing)."""
    az = np.arctan2(points[:, 1], points[:, 0])
    rng = np.linalg.norm(points[:, :3], axis=1)
    new_ring = np.r_[False, (az[:-1] < 0) & (az[1:] >= 0)]
    same = ~new_ring[1:] & (np.abs(np.diff(az)) < np.radians(0.4))
    jump = np.abs(np.diff(rng)) > np.maximum(0.5, 0.1 * np.minimum(rng[:-1], rng[1:]))
    i = np.where(same & jump)[0]
    near = np.where(rng[i] < rng[i + 1], i, i + 1)
    return points[np.unique(near)]


def project(rig, points):
    X = points @ rig["rect_from_velo"][:3, :3].T + rig["rect_from_velo"][:3, 3]
    X = X[(X[:, 2] > 2.0) & (X[:, 2] < 60.0)]
    uv = X @ rig["K"].T
    return uv[:, :2] / uv[:, 2:3]


def frame_scores(rig, image, uv):
    """Mean truncated edge distance for every (scale, shift) of the grid."""
    edges = cv2.Canny(cv2.GaussianBlur(image, (3, 3), 0), 40, 120)
    dist = cv2.distanceTransform(255 - edges, cv2.DIST_L2, 5)
    cx, h, w = rig["K"][0, 2], image.shape[0], image.shape[1]
    scores = np.full((len(SCALES), len(SHIFTS)), TRUNCATE_PX)
    for a, s in enumerate(SCALES):
        for b, du in enumerate(SHIFTS):
            u = np.rint(cx + s * (uv[:, 0] - cx) + du).astype(int)
            v = np.rint(uv[:, 1]).astype(int)
            ok = (u >= 0) & (u < w) & (v >= 0) & (v < h)
            scores[a, b] = np.mean(np.minimum(dist[v[ok], u[ok]], TRUNCATE_PX))
    return scores


def best(scores):
    a, b = np.unravel_index(np.argmin(scores), scores.shape)
    return SCALES[a], SHIFTS[b]


def main():
    ap = kd.drive_parser(__doc__)
    ap.add_argument("--step", type=int, default=3)
    ap.add_argument("--no-deskew", action="store_true")
    ap.add_argument("--bootstrap", type=int, default=1000)
    ap.add_argument("--reverse-spin", action="store_true",
                    help="deskew as if the head turned counter-clockwise (a check of the spin direction)")
    ap.add_argument("--plant-scale", type=float, default=1.0,
                    help="self-check: scale the projected points about cx first; the fit must return 1 / this")
    args = ap.parse_args()
    rig, n = kd.read_rig(args.drive), kd.frame_count(args.drive)
    poses = kd.read_lidar_poses(args.lidar_poses, n)
    per_frame, counts = [], []
    for k in range(0, n - 1, args.step):
        points = kd.read_scan(args.drive, k)[:, :3].astype(np.float64)
        if not args.no_deskew:
            points = deskew(points, np.linalg.inv(poses[k]) @ poses[k + 1], -1 if args.reverse_spin else 1)
        uv = project(rig, depth_edges(points))
        uv[:, 0] = rig["K"][0, 2] + args.plant_scale * (uv[:, 0] - rig["K"][0, 2])
        per_frame.append(frame_scores(rig, cv2.imread(kd.image_path(args.drive, 0, k), cv2.IMREAD_GRAYSCALE), uv))
        counts.append(len(uv))
    per_frame = np.array(per_frame)
    s, du = best(per_frame.mean(0))
    rng = np.random.default_rng(3)
    boots = np.array([best(per_frame[rng.integers(0, len(per_frame), len(per_frame))].mean(0))
                      for _ in range(args.bootstrap)])
    print(f"{len(per_frame)} frames, {int(np.median(counts))} edge points a frame (median), "
          f"deskew {'off' if args.no_deskew else 'on'}{', reversed spin' if args.reverse_spin else ''}")
    print(f"scale s = {s:.4f} +- {boots[:, 0].std():.4f} (f_images = {s * rig['K'][0, 0]:.1f} px), "
          f"shift du = {du:.2f} +- {boots[:, 1].std():.2f} px ({np.degrees(du / rig['K'][0, 0]):.3f} deg)")
    print(f"mean truncated edge distance {per_frame.mean(0).min():.3f} px at best, "
          f"{per_frame.mean(0)[np.argmin(np.abs(SCALES - 1)), np.argmin(np.abs(SHIFTS))]:.3f} px at s = 1, du = 0")
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
