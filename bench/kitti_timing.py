#!/usr/bin/python3
"""Timestamps and speeds of a KITTI raw drive: cameras, OXTS and Velodyne against each other.

    bench/kitti_timing.py DRIVE [LIDAR_POSES.npy]

Prints
- per stream the frame interval (median, min, max) and each stream's time minus the left
  camera's (median, min, max; ms), the right camera's included (a left/right trigger offset);
- the Velodyne's forward-facing time within its scan, (t - t_start) / (t_end - t_start);
- the speed from successive OXTS positions (Mercator as the KITTI devkit, and a local
  ellipsoidal north/east for comparison) against the recorded horizontal velocity |vn, ve| and
  the forward velocity vf, as medians of per-frame ratios; the ratio again with the positions
  shifted by -2..2 frames against the velocity (a latency shows as a lag of best agreement); and
  the OXTS navigation modes over the drive;
- with LIDAR_POSES.npy (bench/kitti_lidar_odometry.py): path lengths of the LiDAR odometry, the
  OXTS positions and the integrated velocity, the per-frame LiDAR speed against the velocity,
  and the time by which the OXTS heading leads the LiDAR odometry's (from the per-frame heading
  increments against their change), next to what the timestamps say.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_drive as kd  # noqa: E402

WGS84_A, WGS84_E2 = 6378137.0, 6.69437999014e-3


def streams(drive):
    names = {
        "image_00": "image_00/timestamps.txt",
        "image_01": "image_01/timestamps.txt",
        "oxts": "oxts/timestamps.txt",
        "velodyne (forward)": "velodyne_points/timestamps.txt",
        "velodyne start": "velodyne_points/timestamps_start.txt",
        "velodyne end": "velodyne_points/timestamps_end.txt",
    }
    out = {k: kd.read_timestamps(os.path.join(drive, v)) for k, v in names.items()}
    n = {len(v) for v in out.values()}
    if len(n) != 1:
        raise kd.DriveError(f"{drive}: timestamp files of different lengths {sorted(n)}")
    return out


def stats_ms(x):
    return f"median {1e3 * np.median(x):8.2f}  min {1e3 * np.min(x):8.2f}  max {1e3 * np.max(x):8.2f} ms"


def print_timing(t):
    print("frame intervals and offsets to image_00:")
    for name, s in t.items():
        print(f"  {name:20s} interval {stats_ms(np.diff(s))};  minus image_00 {stats_ms(s - t['image_00'])}")
    span = t["velodyne end"] - t["velodyne start"]
    phase = (t["velodyne (forward)"] - t["velodyne start"]) / span
    print(f"  velodyne scan period {stats_ms(span)}; forward-facing at {np.median(phase):.3f} of the scan"
          f" (min {phase.min():.3f}, max {phase.max():.3f})")


def enu_steps(oxts):
    """North/east steps between frames on the ellipsoid (meridional and prime-vertical radii)."""
    lat = np.radians(oxts["lat"])
    w = 1 - WGS84_E2 * np.sin(lat) ** 2
    north_radius, east_radius = WGS84_A * (1 - WGS84_E2) / w**1.5, WGS84_A / np.sqrt(w) * np.cos(lat)
    mid = lambda r: 0.5 * (r[1:] + r[:-1])  # noqa: E731
    return np.c_[mid(east_radius) * np.diff(np.radians(oxts["lon"])), mid(north_radius) * np.diff(lat)]


def print_turn_dependence(oxts, dt, ratio, window=10):
    """Position/velocity speed ratio per window of frames against the turn rate: a smoothed or
    corner-cutting position track loses length in turns only, a scale error everywhere."""
    rate = np.abs(0.5 * (oxts["wu"][1:] + oxts["wu"][:-1]))
    starts = range(0, len(ratio) - window + 1, window)
    r = np.array([np.average(ratio[s:s + window], weights=dt[s:s + window]) for s in starts])
    w = np.degrees([np.mean(rate[s:s + window]) for s in starts])
    slope, intercept = np.polyfit(w, r, 1)
    print(f"  per {window}-frame window: ratio = {intercept:.4f} + {slope:.5f} * |turn rate, deg/s|"
          f" (turn rates {w.min():.1f}..{w.max():.1f} deg/s); straightest third"
          f" {np.mean(r[w <= np.percentile(w, 33)]):.4f}, sharpest third {np.mean(r[w >= np.percentile(w, 67)]):.4f};"
          f" window ratios {r.min():.3f}..{r.max():.3f}, std {r.std():.3f}")


def print_speeds(oxts, t):
    dt = np.diff(t)
    merc = kd.oxts_poses(oxts)[:, :2, 3]
    v_merc = np.linalg.norm(np.diff(merc, axis=0), axis=1) / dt
    v_enu = np.linalg.norm(enu_steps(oxts), axis=1) / dt
    v_hor = np.hypot(oxts["vn"], oxts["ve"])
    mid = lambda v: 0.5 * (v[1:] + v[:-1])  # noqa: E731
    print("speed from positions against the recorded velocity (median of per-frame ratios):")
    print(f"  Mercator / |vn,ve| {np.median(v_merc / mid(v_hor)):.4f}, ellipsoid / |vn,ve|"
          f" {np.median(v_enu / mid(v_hor)):.4f}, |vn,ve| / vf {np.median(v_hor / oxts['vf']):.4f};"
          f" medians {np.median(v_enu):.3f} vs {np.median(mid(v_hor)):.3f} m/s")
    print_turn_dependence(oxts, dt, v_enu / mid(v_hor))
    for key in ("navstat", "posmode", "velmode", "orimode", "numsats"):
        values, counts = np.unique(oxts[key], return_counts=True)
        print(f"  {key}: " + ", ".join(f"{v:g} x{c}" for v, c in zip(values, counts)))
    print(f"  pos_accuracy {np.median(oxts['pos_accuracy']):.3f} m,"
          f" vel_accuracy {np.median(oxts['vel_accuracy']):.3f} m/s (medians)")


def print_lidar(oxts, t, lidar):
    dt = np.diff(t)
    steps = np.linalg.norm(np.diff(lidar[:, :3, 3], axis=0), axis=1)
    v_hor = np.hypot(oxts["vn"], oxts["ve"])
    integrated = np.sum(0.5 * (v_hor[1:] + v_hor[:-1]) * dt)
    print(f"path: LiDAR odometry {steps.sum():.2f} m, OXTS positions (ellipsoid) "
          f"{np.linalg.norm(enu_steps(oxts), axis=1).sum():.2f} m, integrated |vn,ve| {integrated:.2f} m")
    r = steps / (0.5 * (v_hor[1:] + v_hor[:-1]) * dt)
    mad = np.median(np.abs(r - np.median(r)))
    print(f"  LiDAR step / (|vn,ve| dt) per frame: median {np.median(r):.4f}, MAD {mad:.4f}")


def print_attitude_lag(oxts, lidar, velo_from_imu, t_velo, t_oxts):
    """Time lead of the OXTS heading over the LiDAR's: per frame, heading increment difference
    against the change of the LiDAR's increment (o(t) = l(t + tau) gives slope tau / frame)."""
    imu_from_velo = np.linalg.inv(velo_from_imu)
    dl = np.array([kd.rotation_vector((imu_from_velo @ np.linalg.inv(a) @ b @ velo_from_imu)[:3, :3])[2]
                   for a, b in zip(lidar[:-1], lidar[1:])])
    do = np.diff(np.unwrap(oxts["yaw"][:len(lidar)]))
    tau, sigma = kd.lead_time(do, dl, np.median(np.diff(t_velo)))
    print(f"OXTS heading leads the LiDAR's by {1e3 * tau:+.1f} +- {1e3 * sigma:.1f} ms"
          f" (timestamps say {1e3 * np.median(t_oxts - t_velo):+.1f} ms)")


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    drive = sys.argv[1]
    t = streams(drive)
    oxts = kd.read_oxts(drive)
    print_timing(t)
    print_speeds(oxts, t["oxts"])
    if len(sys.argv) == 3:
        lidar = kd.read_lidar_poses(sys.argv[2], len(t["image_00"]))
        print_lidar(oxts, t["velodyne (forward)"], lidar)
        print_attitude_lag(oxts, lidar, kd.read_rig(drive)["velo_from_imu"], t["velodyne (forward)"], t["oxts"])
    return 0


if __name__ == "__main__":
    sys.exit(kd.run_main(main))
