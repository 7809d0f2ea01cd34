#!/usr/bin/python3
"""What the timing assumptions of an extract drive's import cost, measured on the imported session.

    bench/kitti_extract_timing.py SESSION [--max-lag-ms 100] [--bootstrap 500]

SESSION: a session written by `stereocal import-kitti` from an extract drive (docs/kitti.md
"Extract drives"), with --oxts-timing nominal and --lidar-timing image-index. Prints

- the OXTS time offset: the heading increment between successive left images from the images
  (corners tracked by bench/kitti_rotation_check.py's `track`, rotation by its
  `essential_rotation`, the angle about the rectified camera's y axis, which is the body's
  down axis) against nav0's yaw increment over the same interval shifted by a lag of
  -MAX..+MAX ms (yaw interpolated linearly between packets). Per lag a least-squares gain and
  the RMS residual of the best 95 % of intervals. At the lag of the smallest residual nav0's
  sample labelled t + lag is the image's time t, so -lag is the time to add to nav0's times
  (import-kitti --oxts-offset-ms); its 1-sigma from a bootstrap over intervals, and the lag of
  each half of the drive on its own;
- the scan-to-image index offset: each lidar0 depth map's depth discontinuities (the nearer point
  of a range jump between neighbouring points of one row) against the Canny edges of the left
  image k frames away, k = -2..4, as the mean distance to the nearest edge truncated at 4 px; the
  offset k of the smallest mean says scan i belongs to image i + k (--lidar-index-offset k). 1-sigma of the differences by a bootstrap.
"""
import argparse
import csv
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_rotation_check as krc  # noqa: E402

TRUNCATE_PX = 4.0
JUMP_RATIO = 1.3  # a range jump: the farther neighbour at least 30 % farther
NEIGHBOUR_PX = 3  # neighbours of one row: at most this far apart
SCAN_OFFSETS = (-2, -1, 0, 1, 2, 3, 4)


def read_list(path):
    try:
        with open(path) as f:
            rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    except OSError as e:
        sys.exit(f"error: {path}: {e.strerror}")
    if not rows:
        sys.exit(f"error: {path}: no rows")
    return rows


def read_session(session):
    cam = read_list(os.path.join(session, "cam0", "data.csv"))
    nav = np.array([[float(x) for x in r] for r in read_list(os.path.join(session, "nav0", "data.csv"))])
    lidar_csv = os.path.join(session, "lidar0", "data.csv")
    lidar = read_list(lidar_csv) if os.path.exists(lidar_csv) else []
    times = np.array([int(r[0]) for r in cam], dtype=np.int64)
    paths = [os.path.join(session, "cam0", "data", r[1]) for r in cam]
    scans = {int(r[0]): os.path.join(session, "lidar0", "data", r[1]) for r in lidar}
    K = read_k(os.path.join(session, "session.yaml"))
    return times, paths, nav, scans, K


def read_k(path):
    """fx = fy, cx, cy are not in session.yaml; the drive's P_rect_00 is (docs/kitti.md)."""
    calib = os.path.join(os.path.dirname(os.path.abspath(path)), "..", "cal", "left.cameramodel")
    if os.path.exists(calib):
        import mrcal  # only when the bench's CALDIR is next to the session

        m = mrcal.cameramodel(calib)
        fx, fy, cx, cy = m.intrinsics()[1][:4]
        return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]])
    return np.array([[721.5377, 0, 609.5593], [0, 721.5377, 172.854], [0, 0, 1]])


def image_yaw_increments(times, paths, K):
    """(t0, t1, yaw increment [rad]) for successive imported frames 0.08-0.12 s apart."""
    out = []
    prev = cv2.imread(paths[0], cv2.IMREAD_GRAYSCALE)
    for k in range(1, len(paths)):
        cur = cv2.imread(paths[k], cv2.IMREAD_GRAYSCALE)
        dt = 1e-9 * (times[k] - times[k - 1])
        if 0.08 < dt < 0.12:
            a, b = krc.track([prev, cur], 0, 1)
            if len(a) >= krc.MIN_POINTS:
                R = krc.essential_rotation(a, b, K)
                out.append((times[k - 1], times[k], np.arctan2(R[0, 2], R[2, 2])))
        prev = cur
    return np.array(out)


def nav_yaw(nav):
    return nav[:, 0].astype(np.int64), np.unwrap(nav[:, 6])


def trimmed_mean(x, keep=0.95):
    """Mean of the smallest KEEP of x: a few intervals whose essential matrix failed (moving cars)
    would otherwise set the minimum."""
    return np.mean(np.sort(x)[: max(1, int(keep * len(x)))])


def lag_scan(inc, nav, max_lag_ms):
    t_nav, yaw = nav_yaw(nav)
    t0, t1, img = inc[:, 0].astype(np.int64), inc[:, 1].astype(np.int64), inc[:, 2]
    rows = []
    for lag_ms in np.arange(-max_lag_ms, max_lag_ms + 0.5, 1.0):
        lag_ns = int(lag_ms * 1e6)
        nav_inc = np.interp(t1 + lag_ns, t_nav, yaw) - np.interp(t0 + lag_ns, t_nav, yaw)
        gain = np.dot(nav_inc, img) / np.dot(nav_inc, nav_inc)
        rows.append((lag_ms, gain, np.sqrt(trimmed_mean((img - gain * nav_inc) ** 2)), nav_inc))
    return rows


def best_lag(inc, nav, max_lag_ms, rng, bootstrap):
    rows = lag_scan(inc, nav, max_lag_ms)
    lags = np.array([r[0] for r in rows])
    best = int(np.argmin([r[2] for r in rows]))
    draws = []
    img = inc[:, 2]
    for _ in range(bootstrap):
        pick = rng.integers(0, len(img), len(img))
        res = [trimmed_mean((img[pick] - r[1] * r[3][pick]) ** 2) for r in rows]
        draws.append(lags[int(np.argmin(res))])
    return rows, best, np.std(draws)


def edge_points(depth):
    """(row, col) of the nearer point of each range jump between row neighbours."""
    pts = []
    for v in range(depth.shape[0]):
        us = np.flatnonzero(depth[v])
        if len(us) < 2:
            continue
        z = depth[v, us].astype(float)
        near = (np.diff(us) <= NEIGHBOUR_PX)
        jump = np.maximum(z[1:], z[:-1]) > JUMP_RATIO * np.minimum(z[1:], z[:-1])
        for j in np.flatnonzero(near & jump):
            pts.append((v, us[j] if z[j] < z[j + 1] else us[j + 1]))
    return np.array(pts, dtype=int).reshape(-1, 2)


def edge_distance(image):
    edges = cv2.Canny(cv2.GaussianBlur(image, (3, 3), 0), 50, 150)
    return cv2.distanceTransform(255 - edges, cv2.DIST_L2, 3)


def scan_offsets(times, paths, scans):
    """Per scan, the mean truncated edge distance against the images SCAN_OFFSETS frames away."""
    index = {int(t): k for k, t in enumerate(times)}
    per_scan = []
    for t, path in sorted(scans.items()):
        k = index.get(t)
        if k is None or k + min(SCAN_OFFSETS) < 0 or k + max(SCAN_OFFSETS) >= len(paths):
            continue
        pts = edge_points(cv2.imread(path, cv2.IMREAD_UNCHANGED))
        if len(pts) < 50:
            continue
        scores = []
        for off in SCAN_OFFSETS:
            dist = edge_distance(cv2.imread(paths[k + off], cv2.IMREAD_GRAYSCALE))
            scores.append(np.mean(np.minimum(dist[pts[:, 0], pts[:, 1]], TRUNCATE_PX)))
        per_scan.append(scores)
    return np.array(per_scan)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("session")
    ap.add_argument("--max-lag-ms", type=float, default=100)
    ap.add_argument("--bootstrap", type=int, default=500)
    args = ap.parse_args()
    times, paths, nav, scans, K = read_session(args.session)
    rng = np.random.default_rng(1)
    inc = image_yaw_increments(times, paths, K)
    rows, best, sigma = best_lag(inc, nav, args.max_lag_ms, rng, args.bootstrap)
    print(f"OXTS offset: {len(inc)} image intervals, |yaw increment| median "
          f"{np.degrees(np.median(np.abs(inc[:, 2]))):.3f} deg, max {np.degrees(np.abs(inc[:, 2]).max()):.2f} deg")
    for lag, gain, rms, _ in rows[::10]:
        print(f"  lag {lag:+6.0f} ms: gain {gain:.4f}, rms {np.degrees(rms) * 1e3:.2f} mdeg")
    lag = rows[best][0]
    print(f"  best lag {lag:+.0f} ms (1-sigma {sigma:.1f} ms, bootstrap), gain "
          f"{rows[best][1]:.4f}, rms {np.degrees(rows[best][2]) * 1e3:.2f} mdeg: nav0's times "
          f"are {-lag:+.0f} ms off (--oxts-offset-ms {-lag:.0f})")
    half = len(inc) // 2
    for name, part in (("first half", inc[:half]), ("second half", inc[half:])):
        r = lag_scan(part, nav, args.max_lag_ms)
        best_part = r[int(np.argmin([x[2] for x in r]))][0]
        print(f"  {name} ({len(part)} intervals): best lag {best_part:+.0f} ms")
    per_scan = scan_offsets(times, paths, scans)
    if len(per_scan) == 0:
        print("scan offset: no lidar0 depth map with frames on both sides")
        return 0
    mean = per_scan.mean(axis=0)
    boot = [per_scan[rng.integers(0, len(per_scan), len(per_scan))].mean(axis=0) for _ in range(args.bootstrap)]
    sd = np.std(np.array(boot) - np.array(boot)[:, [SCAN_OFFSETS.index(0)]], axis=0)
    print(f"scan offset: {len(per_scan)} scans, mean truncated edge distance (px) per image offset:")
    for off, m, s in zip(SCAN_OFFSETS, mean, sd):
        print(f"  image k{off:+d}: {m:.3f} px (difference to k+0: 1-sigma {s:.3f} px)")
    wins = np.bincount(np.argmin(per_scan, axis=1), minlength=len(SCAN_OFFSETS))
    print("  best per scan: " + ", ".join(f"k{o:+d}: {w}" for o, w in zip(SCAN_OFFSETS, wins)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
