"""Readers for one KITTI raw drive (synced + rectified) as extracted from the KITTI archives.

Imported by the bench/kitti_*.py analysis scripts; numpy only, so that it also runs in a scratch
venv with another numpy (kiss-icp). Every reader raises DriveError naming the file and the problem;
the scripts turn it into exit code 2.

Frames: `imu` is the OXTS body (x forward, y left, z up), `velo` the Velodyne, `cam0` the left grey
camera before rectification, `rect` the rectified left camera (x right, y down, z forward). The
drive's calibration gives velo_from_imu, cam0_from_velo and rect_from_cam0 (R_rect_00).
"""
import argparse
import datetime
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

EARTH_RADIUS_M = 6378137.0  # the KITTI devkit's Mercator radius (WGS84 semi-major axis)
OXTS_FIELDS = ("lat lon alt roll pitch yaw vn ve vf vl vu ax ay az af al au "
               "wx wy wz wf wl wu pos_accuracy vel_accuracy navstat numsats posmode velmode orimode").split()


class DriveError(Exception):
    """Bad or missing input in the drive folder."""


def _numbers(path, line, count=None):
    try:
        values = np.array([float(x) for x in line.split()])
    except ValueError as e:
        raise DriveError(f"{path}: not a list of numbers: {line.strip()[:60]!r}") from e
    if count is not None and values.size != count:
        raise DriveError(f"{path}: expected {count} numbers, got {values.size}")
    if not np.all(np.isfinite(values)):
        raise DriveError(f"{path}: non-finite value in {line.strip()[:60]!r}")
    return values


def read_calib(path):
    """KITTI `key: numbers` calibration file -> dict of float arrays (calib_time skipped)."""
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing calibration file")
    out = {}
    for line in open(path):
        key, sep, rest = line.partition(":")
        if sep and key != "calib_time":
            out[key.strip()] = _numbers(path, rest)
    return out


def _rigid(R, t):
    T = np.eye(4)
    T[:3, :3] = np.asarray(R).reshape(3, 3)
    T[:3, 3] = np.asarray(t).ravel()
    return T


def _require(calib, path, keys):
    missing = [k for k in keys if k not in calib]
    if missing:
        raise DriveError(f"{path}: missing keys {missing}")


def read_rig(drive):
    """The drive's calibration: K of the rectified pair, baseline and the mounting chain."""
    names = {n: os.path.join(drive, f"calib_{n}.txt") for n in ("cam_to_cam", "imu_to_velo", "velo_to_cam")}
    cc, iv, vc = (read_calib(names[n]) for n in ("cam_to_cam", "imu_to_velo", "velo_to_cam"))
    _require(cc, names["cam_to_cam"], ["P_rect_00", "P_rect_01", "R_rect_00"])
    _require(iv, names["imu_to_velo"], ["R", "T"])
    _require(vc, names["velo_to_cam"], ["R", "T"])
    P0, P1 = cc["P_rect_00"].reshape(3, 4), cc["P_rect_01"].reshape(3, 4)
    rect_from_cam0 = _rigid(cc["R_rect_00"], np.zeros(3))
    velo_from_imu = _rigid(iv["R"], iv["T"])
    cam0_from_velo = _rigid(vc["R"], vc["T"])
    return {
        "K": P0[:, :3].copy(),
        "P_rect_00": P0,
        "P_rect_01": P1,
        "baseline_m": -P1[0, 3] / P1[0, 0],
        "velo_from_imu": velo_from_imu,
        "rect_from_velo": rect_from_cam0 @ cam0_from_velo,
        "rect_from_imu": rect_from_cam0 @ cam0_from_velo @ velo_from_imu,
    }


def read_timestamps(path):
    """KITTI timestamps file (`YYYY-MM-DD hh:mm:ss.fffffffff` a line) -> seconds from the first."""
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing timestamps file")
    stamps = []
    for n, line in enumerate(open(path), 1):
        day, _, frac = line.strip().partition(".")
        try:
            whole = datetime.datetime.strptime(day, "%Y-%m-%d %H:%M:%S")
            stamps.append(whole.timestamp() + float("0." + frac))
        except ValueError as e:
            raise DriveError(f"{path}:{n}: not a timestamp: {line.strip()!r}") from e
    if not stamps:
        raise DriveError(f"{path}: empty")
    return np.array(stamps)


def read_oxts(drive):
    """All OXTS packets of the drive -> dict of field name -> array (one value per frame)."""
    folder = os.path.join(drive, "oxts", "data")
    if not os.path.isdir(folder):
        raise DriveError(f"{folder}: missing OXTS folder")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".txt"))
    if not files:
        raise DriveError(f"{folder}: no OXTS packets")
    rows = [_numbers(os.path.join(folder, f), open(os.path.join(folder, f)).read(), len(OXTS_FIELDS))
            for f in files]
    table = np.array(rows)
    return {name: table[:, i] for i, name in enumerate(OXTS_FIELDS)}


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def oxts_poses(oxts):
    """world_from_imu per frame as the KITTI devkit builds it (Mercator x east, y north, z up)."""
    scale = np.cos(np.radians(oxts["lat"][0]))
    x = scale * EARTH_RADIUS_M * np.radians(oxts["lon"])
    y = scale * EARTH_RADIUS_M * np.log(np.tan(np.pi / 4 + np.radians(oxts["lat"]) / 2))
    poses = []
    for k in range(len(x)):
        R = rot_z(oxts["yaw"][k]) @ rot_y(oxts["pitch"][k]) @ rot_x(oxts["roll"][k])
        poses.append(_rigid(R, [x[k], y[k], oxts["alt"][k]]))
    return np.array(poses)


def read_scan(drive, index):
    """One Velodyne scan -> (N, 4) float32 x y z reflectance in the Velodyne frame."""
    path = os.path.join(drive, "velodyne_points", "data", f"{index:010d}.bin")
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing Velodyne scan")
    raw = np.fromfile(path, dtype=np.float32)
    if raw.size == 0 or raw.size % 4:
        raise DriveError(f"{path}: size {raw.size} floats is not a non-empty multiple of 4")
    return raw.reshape(-1, 4)


def read_lidar_poses(path, count):
    """A trajectory of bench/kitti_lidar_odometry.py: (count, 4, 4) velo0_from_velo per scan."""
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing LiDAR trajectory (run bench/kitti_lidar_odometry.py)")
    try:
        poses = np.load(path)
    except ValueError as e:
        raise DriveError(f"{path}: not a numpy array file") from e
    if poses.shape != (count, 4, 4) or not np.all(np.isfinite(poses)):
        raise DriveError(f"{path}: expected {count} finite 4x4 poses, got shape {poses.shape}")
    return poses


def read_tracklets(drive):
    """The drive's labelled objects: type, size (h, w, l m), first frame, (N, 4) tx ty tz rz per frame
    (box bottom centre and heading in the Velodyne frame)."""
    path = os.path.join(drive, "tracklet_labels.xml")
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing tracklet labels")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise DriveError(f"{path}: not XML: {e}") from e
    out = []
    for item in root.find("tracklets").findall("item"):
        try:
            frames = item.find("poses").findall("item")
            poses = [[float(p.find(k).text) for k in ("tx", "ty", "tz", "rz")] for p in frames]
            out.append({"type": item.find("objectType").text, "first_frame": int(item.find("first_frame").text),
                        "hwl": [float(item.find(k).text) for k in ("h", "w", "l")], "poses": np.array(poses)})
        except (AttributeError, TypeError, ValueError) as e:
            raise DriveError(f"{path}: tracklet {len(out)} lacks a field or a number") from e
    return out


def image_path(drive, camera, index):
    path = os.path.join(drive, f"image_{camera:02d}", "data", f"{index:010d}.png")
    if not os.path.isfile(path):
        raise DriveError(f"{path}: missing image")
    return path


def frame_count(drive):
    """Frames of the drive: the number of left images, checked against the OXTS packets."""
    folder = os.path.join(drive, "image_00", "data")
    if not os.path.isdir(folder):
        raise DriveError(f"{folder}: missing image folder (is {drive} a KITTI raw drive?)")
    return len([f for f in os.listdir(folder) if f.endswith(".png")])


def rotation_angle_deg(R):
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def rotation_vector(R):
    """Axis * angle (rad) of a rotation matrix (angles below pi)."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 / np.sinc(angle / np.pi)) if angle > 1e-12 else 0.5 * w


def drive_parser(doc, lidar_poses=True):
    """Command line of the bench/kitti_*.py scripts: DRIVE [LIDAR_POSES.npy] and their own options."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("drive", help="KITTI raw drive folder (synced + rectified)")
    if lidar_poses:
        ap.add_argument("lidar_poses", help="trajectory from bench/kitti_lidar_odometry.py")
    return ap


def read_drive(args):
    """(rig, OXTS packets, frame count, LiDAR trajectory) for a drive_parser command line."""
    rig, oxts, count = read_rig(args.drive), read_oxts(args.drive), frame_count(args.drive)
    if len(oxts["lat"]) != count:
        raise DriveError(f"{args.drive}: {len(oxts['lat'])} OXTS packets for {count} images")
    lidar = read_lidar_poses(args.lidar_poses, count) if hasattr(args, "lidar_poses") else None
    return rig, oxts, count, lidar


def lead_time(inc_a, inc_b, period):
    """Time (s, with 1-sigma) by which series a leads series b, from their per-step increments of
    one angle: a(t) = b(t + tau) gives inc_a - inc_b = (tau / period) (change of inc_b per step)."""
    change = 0.5 * (inc_b[2:] - inc_b[:-2])
    (slope, _), cov = np.polyfit(change, (inc_a - inc_b)[1:-1], 1, cov=True)
    return slope * period, np.sqrt(cov[0, 0]) * period


def run_main(main):
    """Call main(), mapping DriveError to a message naming the file and exit code 2."""
    try:
        return main()
    except DriveError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
