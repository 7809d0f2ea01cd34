"""Frame conventions: ROS (REP 103: ENU navigation frame, FLU body) <-> the session's NED/FRD.

The session stores nav_from_body = Rz(yaw) Ry(pitch) Rx(roll) with NED and FRD axes
(docs/conventions.md). ROS orientations are quaternions (x, y, z, w) of frame_from_body.
Written with numpy (a handful of 3x3 products) so that the venv needs no package beyond
Debian's numpy.
"""
import math

import numpy as np

# Both are permutations/reflections and their own inverses.
NED_FROM_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_FROM_FRD = np.diag([1.0, -1.0, -1.0])


def quat_to_matrix(x, y, z, w):
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (n > 1e-9 and math.isfinite(n)):
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}) has no direction (norm {n})")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat(r):
    """(x, y, z, w) with w >= 0 (Shepperd's method: the largest diagonal term picks the branch)."""
    t = np.trace(r)
    if t > max(r[0, 0], r[1, 1], r[2, 2]):
        s = math.sqrt(1.0 + t) * 2
        q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s)
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
        q = (0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s)
    elif r[1, 1] >= r[2, 2]:
        s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
        q = ((r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s)
    else:
        s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
        q = ((r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s)
    return tuple(-v for v in q) if q[3] < 0 else q


def rpy_to_matrix(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def matrix_to_rpy(r):
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def to_ned_frd(frame_from_body, frame, body):
    """nav_from_body in NED/FRD from a rotation given in `frame` (ENU|NED) and `body` (FLU|FRD)."""
    r = frame_from_body
    if frame == "ENU":
        r = NED_FROM_ENU @ r
    if body == "FLU":
        r = r @ FLU_FROM_FRD
    return r


# Both fixed rotations are their own inverses, so the same products convert back.
from_ned_frd = to_ned_frd


def ros_covariance_to_ned_std(cov):
    """NavSatFix.position_covariance is row-major in ENU (east, north, up): std north, east, down."""
    c = [float(v) for v in cov]
    return tuple(math.sqrt(max(v, 0.0)) for v in (c[4], c[0], c[8]))
