#!/usr/bin/python3
"""Rotation of a KITTI raw drive measured three ways: OXTS, LiDAR odometry, left images.

    bench/kitti_rotation_check.py DRIVE LIDAR_POSES.npy [--gap 5] [--bootstrap 2000]

LIDAR_POSES.npy is one trajectory written by bench/kitti_lidar_odometry.py (velo0_from_velo per
scan). Prints
- the rotation angle first to last frame from the OXTS attitude (roll, pitch, yaw), from the
  integrated body rates (wx wy wz) and level-frame rate (wu, against the heading change), from
  the LiDAR odometry and from the chained image rotations;
- the rotation axis of each, in the rectified left camera (x right, y down, z forward), and the
  angle between the axes (the mounting chain imu -> velo -> cam0 -> rect puts them in one frame);
- per window of GAP frames, the slope of the image yaw (rotation about the camera's y axis) and of
  the OXTS yaw against the LiDAR's, with a bootstrap over windows. An image rotation measured
  with focal f_used is the true one times f_true / f_used, so the image slope against the LiDAR is
  the rectified images' angular focal over 721.54 px, independent of the INS.
Image rotations: Shi-Tomasi corners tracked with pyramidal Lucas-Kanade (forward-backward
checked) over GAP frames, cv2.findEssentialMat (USAC_ACCURATE, which refines on the inliers) and
cv2.recoverPose with the drive's rectified K. --depth, --band, --rows and --mask-objects select the
image points (by stereo depth, distance from cx, image row, and outside the labelled objects' boxes).
"""
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402

MIN_POINTS = 20  # a window with fewer tracked points after the depth / band filter is left out
LK = dict(winSize=(21, 21), maxLevel=3, criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 40, 0.01))


def track(images, start, gap):
    """Corners of image `start` tracked to `start + gap`; forward-backward error under 0.1 px."""
    p0 = cv2.goodFeaturesToTrack(images[start], 3000, 0.01, 7)
    p, alive = p0, np.ones(len(p0), bool)
    for k in range(start, start + gap):
        p_next, st, _ = cv2.calcOpticalFlowPyrLK(images[k], images[k + 1], p, None, **LK)
        p_back, st_b, _ = cv2.calcOpticalFlowPyrLK(images[k + 1], images[k], p_next, None, **LK)
        fb = np.linalg.norm((p_back - p).reshape(-1, 2), axis=1)
        alive &= (st.ravel() == 1) & (st_b.ravel() == 1) & (fb < 0.1)
        p = p_next
    return p0.reshape(-1, 2)[alive], p.reshape(-1, 2)[alive]


def essential_rotation(a, b, K):
    """rect_start_from_rect_end from matched pixels a (start) and b (end) of the left camera."""
    E, inl = cv2.findEssentialMat(a, b, K, method=cv2.USAC_ACCURATE, prob=0.9999, threshold=0.5)
    _, R, _, _ = cv2.recoverPose(E[:3], a, b, K, mask=inl)
    return R.T  # recoverPose gives end_from_start


def object_boxes(tracklets, lidar, rig, which):
    """Per frame, the image rectangles (u0, v0, u1, v1) of the labelled objects: all of them, or
    those that move (more than 2 m in the LiDAR odometry's world over their track)."""
    boxes = {}
    for t in tracklets:
        f0, P = t["first_frame"], t["poses"]
        world = np.array([lidar[f0 + i, :3, :3] @ P[i, :3] + lidar[f0 + i, :3, 3] for i in range(len(P))])
        if which == "moving" and np.linalg.norm(world[-1] - world[0]) < 2.0:
            continue
        h, w, length = t["hwl"]
        corners = np.array([[x, y, z] for x in (-length / 2, length / 2) for y in (-w / 2, w / 2) for z in (0, h)])
        for i, (tx, ty, tz, rz) in enumerate(P):
            X = corners @ kd.rot_z(rz).T + [tx, ty, tz]
            X = X @ rig["rect_from_velo"][:3, :3].T + rig["rect_from_velo"][:3, 3]
            if np.all(X[:, 2] > 0.5):
                uv = (X @ rig["K"].T)[:, :2] / X[:, 2:3]
                boxes.setdefault(f0 + i, []).append((*uv.min(0) - 5, *uv.max(0) + 5))
    return boxes


def outside(points, rects):
    keep = np.ones(len(points), bool)
    for u0, v0, u1, v1 in rects:
        keep &= ~((points[:, 0] >= u0) & (points[:, 0] <= u1) & (points[:, 1] >= v0) & (points[:, 1] <= v1))
    return keep


def stereo_depth(left, right, points, rig):
    """Depth of left-image points from LK disparity to the right image (200 m where under 0.5 px)."""
    p_right, st, _ = cv2.calcOpticalFlowPyrLK(left, right, points.reshape(-1, 1, 2).astype(np.float32), None, **LK)
    d = points[:, 0] - p_right.reshape(-1, 2)[:, 0]
    ok = (st.ravel() == 1) & (d > 0.5) & (np.abs(points[:, 1] - p_right.reshape(-1, 2)[:, 1]) < 1.5)
    return np.where(ok, rig["K"][0, 0] * rig["baseline_m"] / np.where(ok, d, 1), 200.0)


def synthetic_rotation(a, depth, start_from_end, K, rng, noise_px):
    """The same estimator on the tracked points moved by a known motion: its bias on this geometry."""
    X = depth[:, None] * (np.linalg.inv(K) @ np.c_[a, np.ones(len(a))].T).T
    end_from_start = np.linalg.inv(start_from_end)
    Xe = X @ end_from_start[:3, :3].T + end_from_start[:3, 3]
    b = (Xe @ K.T)[:, :2] / Xe[:, 2:3] + rng.normal(0, noise_px, (len(a), 2))
    return essential_rotation(a, b, K)


def relative(poses, a, b, frame_from_sensor):
    """frame_a_from_frame_b rotation of a trajectory given as world_from_sensor."""
    R = poses[a, :3, :3].T @ poses[b, :3, :3]
    M = frame_from_sensor[:3, :3]
    return M @ R @ M.T


def integrate_rates(rates, t):
    """Chain body rates (rad/s) sampled once per frame, trapezoidal in time, -> R per frame."""
    Rs = [np.eye(3)]
    for k in range(len(t) - 1):
        w = 0.5 * (rates[k] + rates[k + 1]) * (t[k + 1] - t[k])
        Rs.append(Rs[-1] @ cv2.Rodrigues(w)[0])
    return np.array(Rs)


def axis(R):
    v = kd.rotation_vector(R)
    return v / np.linalg.norm(v)


def slope_ci(x, y, draws, rng):
    """Least-squares slope of y on x through the origin with a bootstrap 1-sigma over samples."""
    slope = np.dot(x, y) / np.dot(x, x)
    boots = []
    for _ in range(draws):
        i = rng.integers(0, len(x), len(x))
        boots.append(np.dot(x[i], y[i]) / np.dot(x[i], x[i]))
    return slope, np.std(boots)


def oxts_rotations(drive, oxts, n):
    t = kd.read_timestamps(os.path.join(drive, "oxts", "timestamps.txt"))[:n]
    att = kd.oxts_poses(oxts)[:n]
    body = integrate_rates(np.stack([oxts["wx"], oxts["wy"], oxts["wz"]], 1)[:n], t)
    heading_rate = np.concatenate([[0], np.cumsum(0.5 * (oxts["wu"][1:n] + oxts["wu"][:n - 1]) * np.diff(t))])
    return att, body, heading_rate


def print_totals(rig, att, body, heading_rate, lidar, image_chain, oxts, n):
    rect_imu, rect_velo = rig["rect_from_imu"], rig["rect_from_velo"]
    lidar_imu = np.array([np.linalg.inv(rig["velo_from_imu"]) @ P @ rig["velo_from_imu"] for P in lidar])
    rows = {
        "OXTS attitude (roll pitch yaw)": relative(att, 0, n - 1, rect_imu),
        "OXTS body rates wx wy wz integrated": rect_imu[:3, :3] @ body[-1] @ rect_imu[:3, :3].T,
        "LiDAR odometry": relative(lidar, 0, n - 1, rect_velo),
        "left images, chained": image_chain,
    }
    ref = axis(rows["LiDAR odometry"])
    print("rotation first to last frame (deg), axis in rect (x right, y down, z fwd), angle to LiDAR axis:")
    for name, R in rows.items():
        a = axis(R)
        gap = np.degrees(np.arccos(np.clip(np.dot(a, ref), -1, 1)))
        print(f"  {name:38s} {kd.rotation_angle_deg(R):7.3f}  axis {np.round(a, 4)}  {gap:5.2f} deg")
    heading = np.degrees(np.unwrap(oxts["yaw"][:n]))
    print(f"  OXTS heading change {heading[-1] - heading[0]:.3f} deg, integrated wu {np.degrees(heading_rate[-1]):.3f}"
          f" deg; LiDAR expressed in imu: {kd.rotation_angle_deg(lidar_imu[-1, :3, :3]):.3f} deg")


def body_poses(Rs):
    poses = np.tile(np.eye(4), (len(Rs), 1, 1))
    poses[:, :3, :3] = Rs
    return poses


def window_vectors(poses, starts, gap, frame_from_sensor):
    return np.array([kd.rotation_vector(relative(poses, s, s + gap, frame_from_sensor)) for s in starts])


def print_windows(vec, gap, draws, contiguous, period):
    rng = np.random.default_rng(1)
    cumulative = np.degrees(np.sum(np.linalg.norm(vec["lidar"], axis=1)))
    print(f"per window of {gap} frames ({len(vec['lidar'])} windows, LiDAR rotation summed over windows"
          f" {cumulative:.1f} deg), slope against the LiDAR, bootstrap 1-sigma:")
    for comp, label in ((1, "yaw (about y)"), (0, "pitch (about x)"), (2, "roll (about z)")):
        for src in ("image", "synthetic", "oxts", "rates"):
            s, e = slope_ci(vec["lidar"][:, comp], vec[src][:, comp], draws, rng)
            print(f"  {label:16s} {src:9s}/lidar = {s:.4f} +- {e:.4f}")
    s, e = slope_ci(vec["oxts"][:, 1], vec["image"][:, 1], draws, rng)
    print(f"  yaw (about y)    image/oxts  = {s:.4f} +- {e:.4f}")
    if contiguous:
        for src, ref in (("image", "oxts"), ("image", "lidar"), ("oxts", "lidar")):
            tau, sigma = kd.lead_time(vec[src][:, 1], vec[ref][:, 1], period)
            print(f"  yaw of {src} leads {ref} by {1e3 * tau:+.1f} +- {1e3 * sigma:.1f} ms")
    for src, ref in (("image", "lidar"), ("oxts", "lidar"), ("rates", "lidar"), ("image", "oxts")):
        d = np.degrees(vec[src] - vec[ref])
        rms = np.sqrt((d**2).mean(0))
        print(f"  {src:5s} - {ref:5s} per window (deg, x y z): mean {np.round(d.mean(0), 4)}, rms {np.round(rms, 4)}")


def image_windows(args, rig, images, lidar, starts):
    """Image rotation per window, and the estimator run on the same points moved by the LiDAR motion."""
    rng = np.random.default_rng(2)
    M = rig["rect_from_velo"]
    boxes = object_boxes(kd.read_tracklets(args.drive), lidar, rig, args.mask_objects) if args.mask_objects else {}
    img, synthetic = [], []
    for s in starts:
        a, b = track(images, s, args.gap)
        right = cv2.imread(kd.image_path(args.drive, 1, s), cv2.IMREAD_GRAYSCALE)
        depth = stereo_depth(images[s], right, a, rig)
        off_axis = np.abs(a[:, 0] - rig["K"][0, 2])
        keep = (depth >= args.depth[0]) & (depth < args.depth[1])
        keep &= (off_axis >= args.band[0]) & (off_axis < args.band[1])
        keep &= (a[:, 1] >= args.rows[0]) & (a[:, 1] < args.rows[1])
        keep &= outside(a, boxes.get(s, [])) & outside(b, boxes.get(s + args.gap, []))
        a, b, depth = a[keep], b[keep], depth[keep]
        if len(a) < MIN_POINTS:
            img.append(None)
            synthetic.append(None)
            continue
        img.append(essential_rotation(a, b, rig["K"]))
        start_from_end = M @ np.linalg.inv(lidar[s]) @ lidar[s + args.gap] @ np.linalg.inv(M)
        synthetic.append(synthetic_rotation(a, depth, start_from_end, rig["K"], rng, args.noise_px))
    return img, synthetic


def main():
    ap = kd.drive_parser(__doc__)
    ap.add_argument("--gap", type=int, default=5)
    ap.add_argument("--bootstrap", type=int, default=2000)
    ap.add_argument("--depth", type=float, nargs=2, default=[0.0, 1e9], metavar=("LO", "HI"),
                    help="image points with LO <= stereo depth < HI m (200 m where the disparity is under 0.5 px)")
    ap.add_argument("--band", type=float, nargs=2, default=[0.0, 1e9], metavar=("LO", "HI"),
                    help="image points with LO <= |u - cx| < HI px")
    ap.add_argument("--rows", type=float, nargs=2, default=[0.0, 1e9], metavar=("LO", "HI"),
                    help="image points with LO <= v < HI px (in the window's first image)")
    ap.add_argument("--mask-objects", choices=["moving", "all"],
                    help="leave out image points on the drive's labelled objects (tracklet_labels.xml)")
    ap.add_argument("--noise-px", type=float, default=0.1, help="pixel noise of the synthetic check")
    args = ap.parse_args()
    rig, oxts, n, lidar = kd.read_drive(args)
    images = [cv2.imread(kd.image_path(args.drive, 0, k), cv2.IMREAD_GRAYSCALE) for k in range(n)]
    att, body, heading_rate = oxts_rotations(args.drive, oxts, n)
    starts = list(range(0, n - args.gap, args.gap))
    img, synthetic = image_windows(args, rig, images, lidar, starts)
    if any(R is None for R in img):
        print(f"{sum(R is None for R in img)} of {len(img)} windows left out: under {MIN_POINTS} points")
        if all(R is None for R in img):
            raise kd.DriveError(f"{args.drive}: no window has {MIN_POINTS} image points with these filters")
    chain = np.eye(3)
    for R in img:
        chain = chain @ (R if R is not None else np.eye(3))  # a left-out window counts as no rotation
    print_totals(rig, att, body, heading_rate, lidar, chain, oxts, starts[-1] + args.gap + 1)
    kept = [i for i, R in enumerate(img) if R is not None]
    starts, img, synthetic = [starts[i] for i in kept], [img[i] for i in kept], [synthetic[i] for i in kept]
    vec = {
        "image": np.array([kd.rotation_vector(R) for R in img]),
        "synthetic": np.array([kd.rotation_vector(R) for R in synthetic]),
        "lidar": window_vectors(lidar, starts, args.gap, rig["rect_from_velo"]),
        "oxts": window_vectors(att, starts, args.gap, rig["rect_from_imu"]),
        "rates": window_vectors(body_poses(body), starts, args.gap, rig["rect_from_imu"]),
    }
    frame_period = np.median(np.diff(kd.read_timestamps(os.path.join(args.drive, "image_00", "timestamps.txt"))))
    print_windows(vec, args.gap, args.bootstrap, len(starts) == len(range(0, n - args.gap, args.gap)),
                  frame_period * args.gap)
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
