"""Test fixtures for import-bag/export-bag, run with the project's venv python.

  bag_fixtures.py independent DIR   ROS1 bag written with rosbags' own Writer (not export-bag):
                                    ENU/FLU attitude, bayer_rggb8 images, right camera 3 ms late,
                                    one right frame dropped, lz4 chunks; plus DIR/mapping.yaml and
                                    DIR/expected.json (the values the session must contain).
  bag_fixtures.py bad DIR           one bag + mapping per bad-input case (DIR/<case>/...).
  bag_fixtures.py compare A B...    exit 0 when session A and each B have the same frames,
                                    identical image pixels and the same nav/target values; else
                                    print why.

The expected attitude is computed by quaternion products (axis rotations composed as quaternions,
then the fixed NED->ENU and FRD->FLU quaternions), independently of bagio's matrix route.
"""
import json
import math
import os
import sys

import cv2
import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types
T0 = 1_700_000_000_000_000_000
W, H = 64, 48


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qaxis(axis, angle):
    s = math.sin(angle / 2)
    v = [0.0, 0.0, 0.0]
    v["xyz".index(axis)] = s
    return (*v, math.cos(angle / 2))


# ENU_from_NED: 180 deg about the axis (1, 1, 0)/sqrt(2); FRD_from_FLU: 180 deg about x.
Q_ENU_FROM_NED = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)
Q_FLU_FROM_FRD = (1.0, 0.0, 0.0, 0.0)


def enu_flu_quaternion(roll, pitch, yaw):
    """Orientation (ENU frame, FLU body) of the attitude nav_from_body = Rz(yaw) Ry(pitch) Rx(roll)
    given in NED/FRD: q_enu_flu = q_enu_ned * q_ned_frd * q_frd_flu."""
    q_ned_frd = qmul(qmul(qaxis("z", yaw), qaxis("y", pitch)), qaxis("x", roll))
    return qmul(qmul(Q_ENU_FROM_NED, q_ned_frd), Q_FLU_FROM_FRD)


def header(t, frame="f"):
    return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](
        sec=t // 1_000_000_000, nanosec=t % 1_000_000_000), frame_id=frame)


def image_msg(t, data, encoding, w=W, h=H, step=None):
    return T["sensor_msgs/msg/Image"](header=header(t), height=h, width=w, encoding=encoding,
                                      is_bigendian=0, step=step if step is not None else w,
                                      data=np.frombuffer(bytes(data), dtype=np.uint8))


def fix_msg(t, lat, lon, alt, std_e, std_n, std_u):
    cov = np.zeros(9)
    cov[0], cov[4], cov[8] = std_e ** 2, std_n ** 2, std_u ** 2
    return T["sensor_msgs/msg/NavSatFix"](
        header=header(t), status=T["sensor_msgs/msg/NavSatStatus"](status=0, service=1),
        latitude=lat, longitude=lon, altitude=alt, position_covariance=cov,
        position_covariance_type=2)


def imu_msg(t, q):
    v3 = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return T["sensor_msgs/msg/Imu"](
        header=header(t), orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        orientation_covariance=np.zeros(9), angular_velocity=v3, angular_velocity_covariance=np.zeros(9),
        linear_acceleration=v3, linear_acceleration_covariance=np.zeros(9))


def bayer_rggb(bgr):
    """RGGB mosaic of a colour image: R at (even, even), G at (even, odd) and (odd, even), B at (odd, odd)."""
    m = np.empty(bgr.shape[:2], np.uint8)
    m[0::2, 0::2] = bgr[0::2, 0::2, 2]
    m[0::2, 1::2] = bgr[0::2, 1::2, 1]
    m[1::2, 0::2] = bgr[1::2, 0::2, 1]
    m[1::2, 1::2] = bgr[1::2, 1::2, 0]
    return m


def write_bag(path, messages, compression=None):
    """messages: (topic, msgtype, t, msg); written in time order."""
    w = Writer(path)
    if compression:
        w.set_compression(compression)
    conns = {}
    with w:
        for topic, typ, t, msg in sorted(messages, key=lambda m: m[2]):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=TS)
            if msg is not None:
                w.write(conns[topic], t, TS.serialize_ros1(msg, typ))


MAPPING = """format: stereocal-bag-mapping/1
cameras:
  left: {{topic: /left/image_raw}}
  right: {{topic: {right}, stamp: header}}
max_pair_dt_ms: 5
nav:
  position: {{topic: /gps/fix}}
  attitude: {{topic: /imu/data, frame: ENU, body: FLU}}
targets:
  target0: {{topic: /boat/fix, size_m: [5, 2, 1.5], antenna_m: [0.5, 0, -2.2]}}
session:
  rig: "independent writer"
  baseline_m: 1.8
  body_from_cam0: {{t_m: [2, -0.9, -2.5], rpy_deg: [90, 0, 90]}}
"""

R, G, B = 200, 100, 50  # uniform colour of the scene: grey = 0.299 R + 0.587 G + 0.114 B


def scene_messages(frames=6, drop_right=3, right_offset_ns=3_000_000, right_size=(W, H),
                   bad_step_at=None):
    msgs, nav = [], []
    bgr = np.zeros((H, W, 3), np.uint8)
    bgr[:] = (B, G, R)
    mosaic = bayer_rggb(bgr).tobytes()
    for i in range(frames):
        t = T0 + i * 100_000_000
        msgs.append(("/left/image_raw", "sensor_msgs/msg/Image", t, image_msg(t, mosaic, "bayer_rggb8")))
        if i != drop_right:
            rw, rh = right_size
            data = np.full(rw * rh, 90, np.uint8).tobytes()
            msg = image_msg(t + right_offset_ns, data, "mono8", rw, rh)
            if bad_step_at == i:  # header claims far more rows than the data holds
                msg = image_msg(t + right_offset_ns, data, "mono8", rw, 1_000_000, step=rw)
            msgs.append(("/right/image_raw", "sensor_msgs/msg/Image", t + right_offset_ns, msg))
    for k in range(-2, 2 * frames + 2):  # 20 Hz nav, covering every image
        t = T0 + k * 50_000_000
        roll, pitch, yaw = 0.02 + 0.001 * k, -0.01 + 0.0005 * k, math.radians(30.0) + 0.01 * k
        lat, lon, alt = 63.43 + 1e-6 * k, 10.39 + 2e-6 * k, 1.5 + 0.01 * k
        msgs.append(("/gps/fix", "sensor_msgs/msg/NavSatFix", t, fix_msg(t, lat, lon, alt, 0.3, 0.4, 0.8)))
        msgs.append(("/imu/data", "sensor_msgs/msg/Imu", t, imu_msg(t, enu_flu_quaternion(roll, pitch, yaw))))
        nav.append([t, lat, lon, alt, roll, pitch, yaw, 0.4, 0.3, 0.8])
    targets = []
    for k in range(0, frames):
        t = T0 + k * 100_000_000 + 7_000_000
        lat, lon = 63.431 + 1e-6 * k, 10.391
        msgs.append(("/boat/fix", "sensor_msgs/msg/NavSatFix", t, fix_msg(t, lat, lon, 0.5, 0.05, 0.05, 0.1)))
        targets.append([t, lat, lon, 0.5, 0.05, 0.1])
    return msgs, nav, targets


def make_independent(d):
    os.makedirs(d, exist_ok=True)
    msgs, nav, targets = scene_messages()
    write_bag(os.path.join(d, "independent.bag"), msgs, Writer.CompressionFormat.LZ4)
    with open(os.path.join(d, "mapping.yaml"), "w") as f:
        f.write(MAPPING.format(right="/right/image_raw"))
    left = [T0 + i * 100_000_000 for i in range(6)]
    expected = {"pairs": [[t, t + 3_000_000] for i, t in enumerate(left) if i != 3],
                "unpaired_left": [left[3]], "grey": 0.299 * R + 0.587 * G + 0.114 * B,
                "nav": nav, "target0": targets}
    with open(os.path.join(d, "expected.json"), "w") as f:
        json.dump(expected, f)


def make_bad(d):
    def case(name, messages=None, mapping=None, bag_name="in.bag"):
        c = os.path.join(d, name)
        os.makedirs(c, exist_ok=True)
        if messages is not None:
            write_bag(os.path.join(c, bag_name), messages)
        with open(os.path.join(c, "mapping.yaml"), "w") as f:
            f.write(mapping or MAPPING.format(right="/right/image_raw"))
        return c

    good, _, _ = scene_messages()
    case("missing_topic", good, MAPPING.format(right="/right/image_rect"))
    case("wrong_type", good, MAPPING.format(right="/gps/fix"))
    case("empty", [(t, typ, 0, None) for t, typ in {(m[0], m[1]) for m in good}])
    case("typo", good, MAPPING.format(right="/right/image_raw").replace("baseline_m", "baseline"))
    case("size_differs", scene_messages(right_size=(32, 24))[0])
    case("bad_step", scene_messages(bad_step_at=2)[0])
    c = case("unindexed", good)
    # A recorder killed before closing leaves index_pos = 0 in the bag header (the index is
    # written at close): patch a complete bag back into that state.
    path = os.path.join(c, "in.bag")
    data = bytearray(open(path, "rb").read())
    k = data.index(b"index_pos=") + len(b"index_pos=")
    data[k:k + 8] = bytes(8)
    open(path, "wb").write(bytes(data))


def read_csv(path):
    with open(path) as f:
        return [line.strip().split(",") for line in f if line.strip() and not line.startswith("#")]


def compare(a, b):
    problems = []
    for cam in ("cam0", "cam1"):
        ra, rb = read_csv(f"{a}/{cam}/data.csv"), read_csv(f"{b}/{cam}/data.csv")
        if [r[0] for r in ra] != [r[0] for r in rb]:
            problems.append(f"{cam}: timestamps differ ({len(ra)} vs {len(rb)} frames)")
            continue
        for (ta, fa), (_, fb) in zip(ra, rb):
            ia = cv2.imread(f"{a}/{cam}/data/{fa}", cv2.IMREAD_UNCHANGED)
            ib = cv2.imread(f"{b}/{cam}/data/{fb}", cv2.IMREAD_UNCHANGED)
            if ia is None or ib is None or ia.shape != ib.shape or not np.array_equal(ia, ib):
                problems.append(f"{cam} {ta}: pixels differ")
    for track in ["nav0"] + sorted(x for x in os.listdir(a) if x.startswith("target")):
        pa, pb = f"{a}/{track}/data.csv", f"{b}/{track}/data.csv"
        if not os.path.exists(pa):
            continue
        if not os.path.exists(pb):
            problems.append(f"{track}: missing in {b}")
            continue
        va = np.array(read_csv(pa), dtype=np.float64)
        vb = np.array(read_csv(pb), dtype=np.float64)
        if va.shape != vb.shape or not np.array_equal(va[:, 0], vb[:, 0]):
            problems.append(f"{track}: samples or timestamps differ")
            continue
        # 15 significant digits: the text precision the session writers guarantee.
        bad = ~np.isclose(va[:, 1:], vb[:, 1:], rtol=1e-14, atol=1e-14)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            problems.append(f"{track}: row {i} column {j + 1}: {va[i, j + 1]!r} vs {vb[i, j + 1]!r}")
    for p in problems:
        print(f"{b}: {p}")
    return 1 if problems else 0


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "independent":
        make_independent(sys.argv[2])
    elif cmd == "bad":
        make_bad(sys.argv[2])
    elif cmd == "compare":
        sys.exit(max(compare(sys.argv[2], b) for b in sys.argv[3:]))
