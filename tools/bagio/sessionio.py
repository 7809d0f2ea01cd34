"""Reading and writing the parts of a session folder that bagio needs (docs/session-format.md).

The C++ reader (core/session.cc) validates a session; the export command opens the session there
first, so this module reads only what the bag needs and trusts the format.
"""
import math
import os
import shutil

from ruamel.yaml import YAML

from .errors import BagInputError

NAV_HEADER = ("#timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],"
              "std_north [m],std_east [m],std_down [m]")
TARGET_HEADER = "#timestamp [ns],lat [deg],lon [deg],alt [m],std_h [m],std_v [m]"
FRAME_HEADER = "#timestamp [ns],filename"


def fmt(v):
    """Shortest text that reads back bit-exactly, like the C++ writers (%.15g, else %.17g)."""
    v = float(v)
    s = "%.15g" % v
    return s if float(s) == v else "%.17g" % v


def quoted(s):
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


def write_csv(path, header, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(str(r[0]) if i == 0 else (x if isinstance(x, str) else fmt(x))
                             for i, x in enumerate(r)) + "\n")


def read_csv(path, ncols):
    rows = []
    with open(path, "r", encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [x.strip() for x in line.split(",")]
            if len(fields) != ncols:
                raise BagInputError(f"{path}:{n}: expected {ncols} columns, found {len(fields)}")
            rows.append(fields)
    return rows


def read_session_yaml(session_dir):
    path = os.path.join(session_dir, "session.yaml")
    with open(path, "r", encoding="utf-8") as f:
        return YAML(typ="safe").load(f)


def session_yaml_text(info):
    """session.yaml in the layout of the C++ SessionWriter, plus the import keys."""
    out = ["# stereocal session (docs/session-format.md). Camera x right, y down, z forward; body x bow,",
           "# y starboard, z down; body_from_cam0 rotation = Rz(yaw) Ry(pitch) Rx(roll); time int64 ns.",
           "format: stereocal-session/1"]
    if info.get("rig"):
        out.append(f"rig: {quoted(info['rig'])}")
    out.append(f"source: {quoted(info['source'])}")
    out.append(f"image_size: [{info['width']}, {info['height']}]")
    out.append("cameras: [cam0, cam1]")
    if info.get("baseline_m") is not None:
        out.append(f"baseline_m: {fmt(info['baseline_m'])}")
    if info.get("body_from_cam0"):
        b = info["body_from_cam0"]
        out.append("body_from_cam0: {t_m: [%s], rpy_deg: [%s]}" % (
            ", ".join(fmt(x) for x in b["t_m"]), ", ".join(fmt(x) for x in b["rpy_deg"])))
    boats = info.get("target_boats") or []
    if boats:
        out.append("target_boats:")
        for name, size, antenna in boats:
            out.append("  %s: {size_m: [%s], antenna_m: [%s]}" % (
                name, ", ".join(fmt(x) for x in size), ", ".join(fmt(x) for x in antenna)))
    out.append(f"pair_tolerance_ms: {fmt(info['pair_tolerance_ms'])}")
    bag = info.get("source_bag")
    if bag:
        out.append("source_bag:")
        out.append(f"  name: {quoted(bag['name'])}")
        out.append(f"  size_bytes: {bag['size_bytes']}")
        out.append(f"  sha256_first_mib: {quoted(bag['sha256_first_mib'])}")
        out.append(f"  converter: {quoted(bag['converter'])}")
        out.append("  topics: {" + ", ".join(f"{k}: {quoted(v)}" for k, v in bag["topics"]) + "}")
        p = bag["pairing"]
        out.append("  pairing: {" + ", ".join(
            f"{k}: {v if isinstance(v, int) else fmt(v)}" for k, v in p.items()) + "}")
    return "\n".join(out) + "\n"


def check_finite(where, *values):
    for v in values:
        if not math.isfinite(v):
            raise BagInputError(f"{where}: value {v} is not a finite number")


def temp_dir_beside(out, tag):
    """A fresh folder `.NAME.TAG-PID` beside `out`, where a result is made before it is renamed to
    `out` (on the same file system, so the rename is atomic)."""
    parent = os.path.dirname(out)
    if not os.path.isdir(parent):
        raise BagInputError(f"{out}: parent folder {parent} does not exist")
    tmp = os.path.join(parent, f".{os.path.basename(out)}.{tag}-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    return tmp
