"""import-bag: a ROS bag and a mapping file -> a session folder (docs/bags.md).

Streams the bag once in bag order; images are decoded and written by a small thread pool
(OpenCV releases the GIL) with a bounded number of messages in flight, so memory does not grow
with the bag. Everything is written to a temporary folder beside --out and renamed at the end:
nothing appears at --out on failure.
"""
import collections
import concurrent.futures
import math
import os
import shutil
import time

import cv2
import numpy as np
from importlib.metadata import version as package_version

from . import VERSION, bagfile, frames, images, pairing, sessionio
from .errors import BagInputError, BagRuntimeError
from .mapping import all_topics, load_mapping
from .progress import Progress

CAMERA_TYPES = (bagfile.IMAGE, bagfile.COMPRESSED)


def parse_time(text, bag_start_ns, option):
    """An integer is ns since the epoch; 'X.Ys' is seconds after the bag's first message."""
    if text is None:
        return None
    try:
        if text.endswith("s"):
            return bag_start_ns + int(round(float(text[:-1]) * 1e9))
        return int(text)
    except ValueError:
        raise BagInputError(f"{option} {text}: expected ns since the epoch (integer) or seconds "
                            "after the bag start with an 's' suffix (e.g. 12.5s)") from None


def stamp_ns(msg, recv_ns, spec, where):
    if spec.stamp == "receive":
        return recv_ns
    header = getattr(msg, "header", None)
    if header is None:
        raise BagInputError(f"{where}: message has no header; use stamp: receive for this topic")
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def check_topics(reader, m, bag):
    """Every mapped topic exists with a usable type; returns {topic: (role, spec)}."""
    present = reader.topics
    if sum(i.msgcount for i in present.values()) == 0:
        raise BagInputError(f"{bag}: the bag has no messages (topics: {bagfile.topic_table(reader)})")
    expected = {"cam0": CAMERA_TYPES, "cam1": CAMERA_TYPES, "nav0_position": (bagfile.NAVSATFIX,),
                "nav0_attitude": (bagfile.IMU, bagfile.QUATERNION)}
    by_topic = {}
    for role, spec in all_topics(m):
        if spec.topic not in present:
            raise BagInputError(f"{bag}: topic '{spec.topic}' ({role} in {m.path}) is not in the bag; "
                                f"topics present: {bagfile.topic_table(reader)}")
        typ = present[spec.topic].msgtype
        allowed = expected.get(role, (bagfile.NAVSATFIX,))
        free_form = role == "nav0_attitude" and m.attitude.fields
        if typ not in allowed and not free_form:
            raise BagInputError(f"{bag}: topic '{spec.topic}' ({role} in {m.path}) has type {typ}, "
                                f"expected {' or '.join(allowed)}"
                                + (" (or set nav.attitude.fields for a roll/pitch/yaw message)"
                                   if role == "nav0_attitude" else ""))
        if spec.topic in by_topic:
            raise BagInputError(f"{m.path}: topic '{spec.topic}' is mapped twice "
                                f"({by_topic[spec.topic][0]} and {role})")
        by_topic[spec.topic] = (role, spec)
    return by_topic


def write_image(msg, msgtype, t, cam_dir, where):
    """Decodes one image message and writes it; returns (t, file name, width, height)."""
    if msgtype == bagfile.IMAGE:
        grey, original, ext = images.raw_to_gray(msg, where), None, "png"
    else:
        grey, original, ext = images.compressed_to_gray(msg, where)
    name = f"{t}.{ext}"
    path = os.path.join(cam_dir, name)
    if original is not None:
        with open(path, "wb") as f:
            f.write(original)
    elif not cv2.imwrite(path, grey):
        raise BagRuntimeError(f"{path}: writing the image failed")
    return t, name, grey.shape[1], grey.shape[0]


def get_field(msg, path, where):
    v = msg
    for part in path.split("."):
        if not hasattr(v, part):
            raise BagInputError(f"{where}: message has no field '{path}' (nav.attitude.fields)")
        v = getattr(v, part)
    try:
        return float(v)
    except (TypeError, ValueError):
        raise BagInputError(f"{where}: field '{path}' is not a number") from None


def attitude_matrix(msg, msgtype, spec, where):
    """nav_from_body (NED/FRD) of an Imu, QuaternionStamped or roll/pitch/yaw message."""
    if spec.fields:
        rpy = [get_field(msg, spec.fields[k], where) for k in ("roll", "pitch", "yaw")]
        if spec.units == "deg":
            rpy = [math.radians(v) for v in rpy]
        r = frames.rpy_to_matrix(*rpy)
    else:
        if msgtype == bagfile.IMU and msg.orientation_covariance[0] == -1:
            raise BagInputError(f"{where}: Imu message without orientation (orientation_covariance[0]"
                                " = -1)")
        q = msg.orientation if msgtype == bagfile.IMU else msg.quaternion
        try:
            r = frames.quat_to_matrix(q.x, q.y, q.z, q.w)
        except ValueError as e:
            raise BagInputError(f"{where}: {e}") from None
    return frames.to_ned_frd(r, spec.frame, spec.body)


class Collector:
    """Per-role timestamps and values gathered while streaming."""

    def __init__(self):
        self.cams = {"cam0": [], "cam1": []}  # (t, name, w, h)
        self.position = []  # (t, lat, lon, alt, std_n, std_e, std_d)
        self.attitude = []  # (t, quaternion x y z w of nav_from_body NED/FRD)
        self.targets = collections.defaultdict(list)  # name -> (t, lat, lon, alt, std_h, std_v)
        self.no_fix = collections.Counter()
        self.counts = collections.Counter()


def fix_values(msg, where, default_std):
    sessionio.check_finite(where, msg.latitude, msg.longitude, msg.altitude)
    if msg.position_covariance_type == 0:
        return default_std
    return frames.ros_covariance_to_ned_std(msg.position_covariance)


def handle_nav(col, role, spec, msg, msgtype, t, where, m):
    if role == "nav0_attitude":
        q = frames.matrix_to_quat(attitude_matrix(msg, msgtype, spec, where))
        col.attitude.append((t, q))
        return
    if msg.status.status < 0:  # STATUS_NO_FIX: no position in this message
        col.no_fix[role] += 1
        return
    if role == "nav0_position":
        std = fix_values(msg, where, spec.std_m)
        col.position.append((t, msg.latitude, msg.longitude, msg.altitude, *std))
    else:
        n, e, d = fix_values(msg, where, (spec.std_m[0], spec.std_m[0], spec.std_m[1]))
        std_h = math.sqrt(0.5 * (n * n + e * e))
        col.targets[role].append((t, msg.latitude, msg.longitude, msg.altitude, std_h, d))


def stream(reader, m, bag, tmp, opts):
    by_topic = check_topics(reader, m, bag)
    conns = [c for c in reader.connections if c.topic in by_topic]
    start = parse_time(opts.start, reader.start_time, "--start")
    end = parse_time(opts.end, reader.start_time, "--end")
    col = Collector()
    for cam in col.cams:
        os.makedirs(os.path.join(tmp, cam, "data"))
    total = sum(c.msgcount for c in conns)
    progress = Progress("import-bag", total, enabled=not opts.quiet)
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=opts.threads)
    in_flight = collections.deque()
    max_in_flight = 2 * opts.threads + 2  # bounds memory: a few decoded images at a time

    def collect(fut_role):
        fut, role = fut_role
        col.cams[role].append(fut.result())

    try:
        for conn, recv_ns, raw in reader.messages(connections=conns):
            progress.step()
            role, spec = by_topic[conn.topic]
            where = f"{bag}: topic '{conn.topic}' message at bag time {recv_ns} ns"
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as e:  # rosbags raises several types for corrupt data
                raise BagInputError(f"{where}: cannot deserialize {conn.msgtype}: {e}") from None
            t = stamp_ns(msg, recv_ns, spec, where)
            if (start is not None and t < start) or (end is not None and t > end):
                continue
            col.counts[role] += 1
            if role in col.cams:
                cam_dir = os.path.join(tmp, role, "data")
                in_flight.append((pool.submit(write_image, msg, conn.msgtype, t, cam_dir, where), role))
                while len(in_flight) > max_in_flight:
                    collect(in_flight.popleft())
            else:
                handle_nav(col, role, spec, msg, conn.msgtype, t, where, m)
        while in_flight:
            collect(in_flight.popleft())
    finally:
        for fut, _ in in_flight:
            fut.cancel()
        pool.shutdown(wait=True)
    col.elapsed_s = progress.finish()
    return col


def check_frames(col, m, by_role, bag):
    """Sorted frames per camera; duplicate stamps and differing image sizes are errors."""
    size = tuple(m.image_size) if m.image_size else None
    size_from = f"session.image_size in {m.path}" if size else None
    for cam in ("cam0", "cam1"):
        lst = sorted(col.cams[cam])
        if not lst:
            raise BagInputError(f"{bag}: topic '{by_role[cam].topic}' ({cam}): no image messages in the "
                                "selected time range")
        for a, b in zip(lst, lst[1:]):
            if a[0] == b[0]:
                raise BagInputError(f"{bag}: topic '{by_role[cam].topic}' ({cam}): two images with the same "
                                    f"timestamp {a[0]} ns (stamp: header with a constant stamp? try "
                                    "stamp: receive)")
        for t, _, w, h in lst:
            if size is None:
                size, size_from = (w, h), f"topic '{by_role[cam].topic}' at {t} ns"
            elif (w, h) != size:
                raise BagInputError(f"{bag}: topic '{by_role[cam].topic}' ({cam}) at {t} ns: image is "
                                    f"{w} x {h}, but {size_from} is {size[0]} x {size[1]}; every "
                                    "image of both cameras must have the same size")
        col.cams[cam] = lst
    return size


def select_pairs(col, tol_ns, every):
    left = [f[0] for f in col.cams["cam0"]]
    right = [f[0] for f in col.cams["cam1"]]
    pairs = pairing.pair(left, right, tol_ns)
    kept = pairs[::every]
    paired_l = {i for i, _ in pairs}
    paired_r = {j for _, j in pairs}
    unpaired = [("cam0", t, pairing.nearest_dt_ns(right, t)) for i, t in enumerate(left)
                if i not in paired_l]
    unpaired += [("cam1", t, pairing.nearest_dt_ns(left, t)) for j, t in enumerate(right)
                 if j not in paired_r]
    dts = [abs(right[j] - left[i]) for i, j in pairs]
    stats = {"left_frames": len(left), "right_frames": len(right), "pairs": len(pairs),
             "pairs_kept": len(kept), "every": every,
             "unpaired_cam0": len(left) - len(paired_l), "unpaired_cam1": len(right) - len(paired_r),
             "max_abs_dt_ms": (max(dts) * 1e-6) if dts else 0.0,
             "median_abs_dt_ms": (float(np.median(dts)) * 1e-6) if dts else 0.0}
    return kept, sorted(unpaired, key=lambda u: u[1]), stats


def write_frames(tmp, col, kept):
    """camN/data.csv of the kept pairs; the other images (unpaired, skipped by --every) go."""
    for cam, idx in (("cam0", 0), ("cam1", 1)):
        keep = {p[idx] for p in kept}
        rows = []
        for k, (t, name, _, _) in enumerate(col.cams[cam]):
            if k in keep:
                rows.append((t, name))
            else:
                os.remove(os.path.join(tmp, cam, "data", name))
        sessionio.write_csv(os.path.join(tmp, cam, "data.csv"), sessionio.FRAME_HEADER, rows)


def slerp(q0, q1, u):
    q0, q1 = np.asarray(q0), np.asarray(q1)
    d = float(np.dot(q0, q1))
    if d < 0:  # shortest way
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + u * (q1 - q0)
    else:
        th = math.acos(d)
        q = (math.sin((1 - u) * th) * q0 + math.sin(u * th) * q1) / math.sin(th)
    return q / np.linalg.norm(q)


def sorted_unique(samples):
    """Sorted by time; later samples with a timestamp already seen are dropped (and counted)."""
    out, dropped = [], 0
    for s in sorted(samples, key=lambda s: s[0]):
        if out and out[-1][0] == s[0]:
            dropped += 1
        else:
            out.append(s)
    return out, dropped


def merge_nav(col, m):
    """nav0 rows at the position times, attitude interpolated (SLERP) between its samples; position
    samples outside the attitude's time span are dropped (no extrapolation)."""
    pos, dup_p = sorted_unique(col.position)
    att, dup_a = sorted_unique(col.attitude)
    where = f"nav.position '{m.position.topic}' / nav.attitude '{m.attitude.topic}'"
    if len(att) < 1 or len(pos) < 1:
        raise BagInputError(f"{where}: needs position and attitude messages in the selected time "
                            f"range (found {len(pos)} fixes, {len(att)} attitudes)")
    att_t = [a[0] for a in att]
    rows, outside = [], 0
    for t, lat, lon, alt, sn, se, sd in pos:
        j = np.searchsorted(att_t, t)
        if j < len(att) and att_t[j] == t:
            q = att[j][1]
        elif 0 < j < len(att):
            u = (t - att_t[j - 1]) / (att_t[j] - att_t[j - 1])
            q = slerp(att[j - 1][1], att[j][1], u)
        else:
            outside += 1
            continue
        roll, pitch, yaw = frames.matrix_to_rpy(frames.quat_to_matrix(*q))
        rows.append((t, lat, lon, alt, roll, pitch, yaw, sn, se, sd))
    if len(rows) < 2:
        raise BagInputError(f"{where}: fewer than 2 position fixes lie inside the attitude's time span "
                            f"({len(rows)} of {len(pos)}); nav0 needs at least 2 samples")
    return rows, {"nav_samples": len(rows), "nav_fixes_outside_attitude": outside,
                  "nav_duplicate_stamps": dup_p + dup_a}


def write_tracks(tmp, col, m):
    stats = {}
    if m.position:
        rows, stats = merge_nav(col, m)
        sessionio.write_csv(os.path.join(tmp, "nav0", "data.csv"), sessionio.NAV_HEADER, rows)
    for spec in m.targets:
        rows, dup = sorted_unique(col.targets[spec.name])
        if len(rows) < 2:
            raise BagInputError(f"targets.{spec.name} topic '{spec.topic}': {len(rows)} fix(es) in the "
                                "selected time range; a target track needs at least 2")
        sessionio.write_csv(os.path.join(tmp, spec.name, "data.csv"), sessionio.TARGET_HEADER, rows)
        stats[f"{spec.name}_samples"] = len(rows)
        stats[f"{spec.name}_duplicate_stamps"] = dup
    for role, n in col.no_fix.items():
        stats[f"{role}_no_fix"] = n
    return stats


def write_report(tmp, bag, m, col, unpaired, pair_stats, track_stats, elapsed_s):
    lines = [f"# import-bag report (bagio {VERSION}): what was read and what was left out",
             f"bag: {sessionio.quoted(os.path.abspath(bag))}",
             f"mapping: {sessionio.quoted(os.path.abspath(m.path))}",
             "messages: {" + ", ".join(f"{k}: {v}" for k, v in sorted(col.counts.items())) + "}",
             "pairing: {" + ", ".join(f"{k}: {v if isinstance(v, int) else sessionio.fmt(v)}"
                                      for k, v in pair_stats.items()) + "}",
             "tracks: {" + ", ".join(f"{k}: {v}" for k, v in track_stats.items()) + "}",
             f"seconds: {elapsed_s:.3f}",
             f"pairs_per_second: {pair_stats['pairs'] / max(elapsed_s, 1e-9):.2f}",
             "# unpaired frames: camera, timestamp [ns], time to the other camera's nearest frame [ms]",
             "unpaired:" + ("" if unpaired else " []")]
    for cam, t, dt in unpaired:
        lines.append(f"  - [{cam}, {t}, {sessionio.fmt(dt * 1e-6) if dt is not None else 'null'}]")
    with open(os.path.join(tmp, "import_report.yaml"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def session_info(bag, m, size, tol_ms, pair_stats):
    name, nbytes, sha = bagfile.fingerprint(bag)
    boats = [(t.name, t.size_m, t.antenna_m) for t in m.targets if t.size_m]
    pstats = {k: pair_stats[k] for k in ("pairs", "unpaired_cam0", "unpaired_cam1", "max_abs_dt_ms",
                                         "median_abs_dt_ms")}
    pstats["pairs_kept"] = pair_stats["pairs_kept"]
    converter = f"stereocal import-bag (bagio {VERSION}, rosbags {package_version('rosbags')})"
    return {"rig": m.rig, "source": converter, "width": size[0], "height": size[1],
            "baseline_m": m.baseline_m, "body_from_cam0": m.body_from_cam0, "target_boats": boats,
            "pair_tolerance_ms": tol_ms,
            "source_bag": {"name": name, "size_bytes": nbytes, "sha256_first_mib": sha,
                           "converter": converter,
                           "topics": [(role, spec.topic) for role, spec in all_topics(m)],
                           "pairing": pstats}}


def prepare_out(out, force):
    out = os.path.abspath(out)
    if os.path.exists(out):
        if not os.path.isdir(out):
            raise BagInputError(f"{out}: exists and is not a folder")
        if os.listdir(out) and not force:
            raise BagInputError(f"{out}: exists and is not empty; use --force to overwrite it")
    return out, sessionio.temp_dir_beside(out, "import")


def commit_out(tmp, out):
    """Renames the finished temporary folder to --out (an old --out, allowed by --force, goes)."""
    old = None
    if os.path.exists(out):
        old = tmp + ".old"
        os.rename(out, old)
    os.rename(tmp, out)
    if old:
        shutil.rmtree(old, ignore_errors=True)


def run_import(opts):
    m = load_mapping(opts.mapping)
    tol_ms = opts.max_pair_dt_ms if opts.max_pair_dt_ms is not None else (
        m.max_pair_dt_ms if m.max_pair_dt_ms is not None else 5.0)
    if not (tol_ms >= 0 and math.isfinite(tol_ms)):
        raise BagInputError(f"--max-pair-dt-ms {tol_ms}: must be >= 0")
    if opts.every < 1:
        raise BagInputError(f"--every {opts.every}: must be >= 1")
    out, tmp = prepare_out(opts.out, opts.force)
    t0 = time.monotonic()
    try:
        reader = bagfile.open_bag(opts.bag)
        try:
            col = stream(reader, m, opts.bag, tmp, opts)
        finally:
            reader.close()
        by_role = dict(all_topics(m))
        size = check_frames(col, m, by_role, opts.bag)
        kept, unpaired, pair_stats = select_pairs(col, int(round(tol_ms * 1e6)), opts.every)
        if len(kept) < 1:
            raise BagInputError(
                f"{opts.bag}: no stereo pair within {sessionio.fmt(tol_ms)} ms "
                f"({pair_stats['left_frames']} left, {pair_stats['right_frames']} right frames); "
                "raise --max-pair-dt-ms or check the stamp source")
        write_frames(tmp, col, kept)
        track_stats = write_tracks(tmp, col, m)
        info = session_info(opts.bag, m, size, tol_ms, pair_stats)
        with open(os.path.join(tmp, "session.yaml"), "w", encoding="utf-8") as f:
            f.write(sessionio.session_yaml_text(info))
        elapsed = time.monotonic() - t0
        write_report(tmp, opts.bag, m, col, unpaired, pair_stats, track_stats, elapsed)
        commit_out(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    print(f"import-bag: {pair_stats['pairs_kept']} stereo pairs "
          f"({pair_stats['unpaired_cam0']} left and {pair_stats['unpaired_cam1']} right frames "
          f"unpaired, tolerance {sessionio.fmt(tol_ms)} ms) in {elapsed:.1f} s "
          f"({pair_stats['pairs'] / max(elapsed, 1e-9):.1f} pairs/s); wrote {out} "
          "(unpaired frames: import_report.yaml)")
    return 0
