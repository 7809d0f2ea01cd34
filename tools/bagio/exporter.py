"""export-bag: a session folder -> a ROS bag, plus the mapping file that imports it back.

Formats: ros1 (a .bag file, Noetic definitions), ros2 (a rosbag2 folder, sqlite3 storage), mcap
(a rosbag2 folder with MCAP storage; when PATH ends in .mcap, the bare .mcap file alone: rosbags
writes MCAP only inside a rosbag2 folder, and that file is complete by itself). Messages follow
ROS conventions: NavSatFix covariance in ENU, Imu orientation of the FLU body in ENU (REP 103).
Images are read one at a time (heap merge over the streams), so memory stays bounded.
"""
import heapq
import os
import shutil
from pathlib import Path

import cv2
import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from . import VERSION, bagfile, frames, sessionio
from .errors import BagInputError, BagRuntimeError
from .progress import Progress

ROOT = "/stereocal"


def image_stream(session, cam, compressed):
    rows = sessionio.read_csv(os.path.join(session, cam, "data.csv"), 2)
    for t, name in rows:
        path = name if name.startswith("/") else os.path.join(session, cam, "data", name)
        yield int(t), ("image", cam, path, compressed)


def nav_stream(session):
    for r in sessionio.read_csv(os.path.join(session, "nav0", "data.csv"), 10):
        yield int(r[0]), ("nav", [float(x) for x in r[1:]])


def target_stream(session, name):
    for r in sessionio.read_csv(os.path.join(session, name, "data.csv"), 6):
        yield int(r[0]), ("target", name, [float(x) for x in r[1:]])


def targets_of(session):
    names = [d for d in os.listdir(session) if d.startswith("target") and d[6:].isdigit()
             and os.path.isfile(os.path.join(session, d, "data.csv"))]
    return sorted(names, key=lambda d: int(d[6:]))


class Messages:
    """Builds the ROS messages with the typestore of the bag's ROS version."""

    def __init__(self, store):
        self.ts = store
        T = store.types
        self.T = T
        self.ros1 = "std_msgs/msg/Header" in T and "seq" in T["std_msgs/msg/Header"].__dataclass_fields__

    def header(self, t, frame_id):
        T = self.T
        stamp = T["builtin_interfaces/msg/Time"](sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
        if self.ros1:
            return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame_id)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

    def image(self, t, cam, path, compressed):
        T = self.T
        if compressed:
            data = Path(path).read_bytes()
            grey = data.startswith(b"\x89PNG") and _is_grey8_png(data)
            if not grey:
                img = _read_grey(path)
                ok, buf = cv2.imencode(".png", img)
                if not ok:
                    raise BagRuntimeError(f"{path}: PNG encoding failed")
                data = buf.tobytes()
            return bagfile.COMPRESSED, T[bagfile.COMPRESSED](
                header=self.header(t, cam), format="mono8; png compressed mono8",
                data=np.frombuffer(data, dtype=np.uint8))
        img = _read_grey(path)
        return bagfile.IMAGE, T[bagfile.IMAGE](
            header=self.header(t, cam), height=img.shape[0], width=img.shape[1], encoding="mono8",
            is_bigendian=0, step=img.shape[1], data=img.reshape(-1))

    def fix(self, t, frame_id, lat, lon, alt, cov_enu):
        T = self.T
        status = T["sensor_msgs/msg/NavSatStatus"](status=0, service=1)
        return bagfile.NAVSATFIX, T[bagfile.NAVSATFIX](
            header=self.header(t, frame_id), status=status, latitude=lat, longitude=lon,
            altitude=alt, position_covariance=np.array(cov_enu, dtype=np.float64),
            position_covariance_type=2)

    def imu(self, t, roll, pitch, yaw):
        T = self.T
        r = frames.from_ned_frd(frames.rpy_to_matrix(roll, pitch, yaw), "ENU", "FLU")
        x, y, z, w = frames.matrix_to_quat(r)
        v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        unknown = np.zeros(9)
        unknown[0] = -1.0  # REP 145: -1 in [0] = this quantity is not provided
        return bagfile.IMU, T[bagfile.IMU](
            header=self.header(t, "base_link"),
            orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
            orientation_covariance=np.zeros(9), angular_velocity=v3,
            angular_velocity_covariance=unknown.copy(), linear_acceleration=v3,
            linear_acceleration_covariance=unknown.copy())


def _read_grey(path):
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise BagInputError(f"{path}: cannot read the image")
    return img


def _is_grey8_png(data):
    # IHDR: bit depth at byte 24, colour type at byte 25 (0 = greyscale).
    return len(data) > 26 and data[12:16] == b"IHDR" and data[24] == 8 and data[25] == 0


def topic_names(cam_compressed):
    cam = {c: f"{ROOT}/{c}/image_raw" + ("/compressed" if cam_compressed else "")
           for c in ("cam0", "cam1")}
    return cam, f"{ROOT}/nav/fix", f"{ROOT}/nav/imu"


class BagWriter:
    """One interface over rosbags' ROS1 and ROS2 writers."""

    def __init__(self, fmt, path):
        self.fmt = fmt
        if fmt == "ros1":
            self.ts = get_typestore(Stores.ROS1_NOETIC)
            self.w = Writer1(path)
            self.serialize = self.ts.serialize_ros1
        else:
            self.ts = get_typestore(bagfile.ROS2_STORE)
            plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
            self.w = Writer2(path, version=9, storage_plugin=plugin)
            self.serialize = self.ts.serialize_cdr
        self.conns = {}

    def __enter__(self):
        self.w.open()
        return self

    def __exit__(self, *exc):
        self.w.close()

    def write(self, topic, t, msgtype, msg):
        conn = self.conns.get(topic)
        if conn is None:
            conn = self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.ts)
        self.w.write(conn, t, self.serialize(msg, msgtype))


def _vec(v):
    return "[" + ", ".join(sessionio.fmt(x) for x in v) + "]"


def mapping_text(info, cam_topics, fix_topic, imu_topic, has_nav, targets, tol_ms):
    boats = info.get("target_boats") or {}
    out = [f"# Mapping for importing this bag back (stereocal import-bag; docs/bags.md). Written by "
           f"stereocal export-bag (bagio {VERSION}).",
           "format: stereocal-bag-mapping/1",
           "cameras:",
           f"  left: {{topic: {cam_topics['cam0']}, stamp: header}}",
           f"  right: {{topic: {cam_topics['cam1']}, stamp: header}}",
           f"max_pair_dt_ms: {sessionio.fmt(tol_ms)}"]
    if has_nav:
        out += ["nav:", f"  position: {{topic: {fix_topic}, stamp: header}}",
                f"  attitude: {{topic: {imu_topic}, stamp: header, frame: ENU, body: FLU}}"]
    if targets:
        out.append("targets:")
        for name in targets:
            line = f"  {name}: {{topic: {ROOT}/{name}/fix, stamp: header"
            if name in boats:
                b = boats[name]
                line += f", size_m: {_vec(b['size_m'])}, antenna_m: {_vec(b.get('antenna_m', [0, 0, 0]))}"
            out.append(line + "}")
    out.append("session:")
    if info.get("rig"):
        out.append(f"  rig: {sessionio.quoted(info['rig'])}")
    out.append(f"  image_size: {_vec(info['image_size'])}")
    if info.get("baseline_m") is not None:
        out.append(f"  baseline_m: {sessionio.fmt(info['baseline_m'])}")
    if info.get("body_from_cam0"):
        b = info["body_from_cam0"]
        out.append(f"  body_from_cam0: {{t_m: {_vec(b.get('t_m', [0, 0, 0]))}, "
                   f"rpy_deg: {_vec(b.get('rpy_deg', [0, 0, 0]))}}}")
    return "\n".join(out) + "\n"


def streams(session, info, compressed):
    cams, _, _ = topic_names(compressed)
    cam_names = info.get("cameras") or ["cam0", "cam1"]
    if len(cam_names) != 2:
        raise BagInputError(f"{session}/session.yaml: key 'cameras': export-bag needs two cameras")
    out = [image_stream(session, c, compressed) for c in cam_names]
    has_nav = os.path.isfile(os.path.join(session, "nav0", "data.csv"))
    if has_nav:
        out.append(nav_stream(session))
    targets = targets_of(session)
    out += [target_stream(session, n) for n in targets]
    return out, has_nav, targets, cams


def write_messages(bag, msgs, merged, cams, fix_topic, imu_topic, progress):
    cam_index = {}
    for t, item in merged:
        kind = item[0]
        if kind == "image":
            cam = item[1]
            # The session's first camera is the left one whatever its folder name.
            role = cam_index.setdefault(cam, f"cam{len(cam_index)}")
            typ, msg = msgs.image(t, role, item[2], item[3])
            bag.write(cams[role], t, typ, msg)
        elif kind == "nav":
            lat, lon, alt, roll, pitch, yaw, sn, se, sd = item[1]
            typ, msg = msgs.fix(t, "gnss", lat, lon, alt, [se * se, 0, 0, 0, sn * sn, 0, 0, 0, sd * sd])
            bag.write(fix_topic, t, typ, msg)
            typ, msg = msgs.imu(t, roll, pitch, yaw)
            bag.write(imu_topic, t, typ, msg)
            progress.step()
        else:
            name, (lat, lon, alt, sh, sv) = item[1], item[2]
            typ, msg = msgs.fix(t, name, lat, lon, alt, [sh * sh, 0, 0, 0, sh * sh, 0, 0, 0, sv * sv])
            bag.write(f"{ROOT}/{name}/fix", t, typ, msg)
        progress.step()


def run_export(opts):
    session = opts.session
    info = sessionio.read_session_yaml(session)
    tol_ms = float(info.get("pair_tolerance_ms", 2.0))
    out = os.path.abspath(opts.out)
    fmt = opts.format
    bare_mcap = fmt == "mcap" and out.endswith(".mcap")
    if fmt == "ros1" and not out.endswith(".bag"):
        raise BagInputError(f"{opts.out}: a ROS1 bag must be named *.bag (readers tell the format by it)")
    if fmt != "ros1" and out.endswith(".bag"):
        raise BagInputError(f"{opts.out}: *.bag is the ROS1 format; use --format ros1 or another name")
    mapping_path = out + ".mapping.yaml"
    for p in (out, mapping_path):
        if os.path.exists(p) and not opts.force:
            raise BagInputError(f"{p}: exists; use --force to overwrite it")
    # A temporary folder beside OUT holds the bag under its final name (rosbag2 names its storage
    # file after the folder) until everything is written; then both files are renamed into place.
    tmp = sessionio.temp_dir_beside(out, "export")
    srcs, has_nav, targets, cams = streams(session, info, opts.compressed)
    _, fix_topic, imu_topic = topic_names(opts.compressed)
    total = sum(len(sessionio.read_csv(os.path.join(session, c, "data.csv"), 2))
                for c in (info.get("cameras") or ["cam0", "cam1"]))
    if has_nav:  # a fix and an attitude per nav0 row
        total += 2 * len(sessionio.read_csv(os.path.join(session, "nav0", "data.csv"), 10))
    total += sum(len(sessionio.read_csv(os.path.join(session, n, "data.csv"), 6)) for n in targets)
    progress = Progress("export-bag", total, enabled=not opts.quiet)
    name = os.path.basename(out)
    bag_tmp = os.path.join(tmp, name[:-len(".mcap")] if bare_mcap else name)
    try:
        with BagWriter(fmt, bag_tmp) as bag:
            msgs = Messages(bag.ts)
            merged = heapq.merge(*srcs, key=lambda x: x[0])
            write_messages(bag, msgs, merged, cams, fix_topic, imu_topic, progress)
        result = bag_tmp
        if bare_mcap:
            inner = sorted(Path(bag_tmp).glob("*.mcap"))
            if len(inner) != 1:
                raise BagRuntimeError(f"{bag_tmp}: expected one .mcap file, found {len(inner)}")
            result = os.path.join(tmp, name)
            os.rename(inner[0], result)
        map_tmp = os.path.join(tmp, name + ".mapping.yaml")
        with open(map_tmp, "w", encoding="utf-8") as f:
            f.write(mapping_text(info, cams, fix_topic, imu_topic, has_nav, targets, tol_ms))
        for p in (out, mapping_path):  # --force: replace what was there
            if os.path.isdir(p) and not os.path.islink(p):
                shutil.rmtree(p)
            elif os.path.exists(p):
                os.remove(p)
        os.rename(result, out)
        os.rename(map_tmp, mapping_path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    progress.finish()
    print(f"export-bag: wrote {out} ({fmt}{', CompressedImage' if opts.compressed else ''}) "
          f"and {mapping_path}")
    return 0
