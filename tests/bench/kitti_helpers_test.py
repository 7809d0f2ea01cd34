#!/usr/bin/python3
"""Checks of the KITTI bench helpers against independent computations (OpenCV, SciPy, hand values).

Exit 0 when all pass, 1 on a failure, 77 (CTest skip) when OpenCV or SciPy is missing.
"""
import os
import sys
import tempfile

try:
    import cv2
    import numpy as np
    from scipy.spatial.transform import Rotation
except ImportError as e:
    print(f"SKIP: {e}")
    sys.exit(77)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import kitti_drive as kd  # noqa: E402
from kitti_extract_timing import edge_points, lag_scan  # noqa: E402
from kitti_lidar_edges import deskew  # noqa: E402
from kitti_mounting import kabsch  # noqa: E402
from kitti_vertical_disparity import design  # noqa: E402

FAILURES = []
PASSED = []


def check(name, ok, detail=""):
    print(f"{'ok  ' if ok else 'FAIL'} {name} {detail}")
    (PASSED if ok else FAILURES).append(name)


def test_rotation_vector(rng):
    for _ in range(20):
        axis = rng.normal(size=3)
        w = axis / np.linalg.norm(axis) * rng.uniform(0.01, 3.0)  # angles below pi
        R = cv2.Rodrigues(w)[0]
        err = np.abs(kd.rotation_vector(R) - w).max()
        angle = abs(kd.rotation_angle_deg(R) - np.degrees(np.linalg.norm(w)))
        if err > 1e-9 or angle > 1e-6:
            return check("rotation_vector against cv2.Rodrigues", False, f"{err:.2e} {angle:.2e}")
    check("rotation_vector against cv2.Rodrigues", True)


def test_oxts_attitude():
    roll, pitch, yaw = 0.1, -0.2, 2.5
    oxts = {"lat": np.array([49.0]), "lon": np.array([8.4]), "alt": np.array([100.0]),
            "roll": np.array([roll]), "pitch": np.array([pitch]), "yaw": np.array([yaw])}
    T = kd.oxts_poses(oxts)[0]
    R = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()  # heading, then pitch, then roll
    x = np.cos(np.radians(49.0)) * 6378137.0 * np.radians(8.4)  # devkit's Mercator, hand-written
    check("oxts_poses attitude against SciPy's ZYX Euler", np.abs(T[:3, :3] - R).max() < 1e-12)
    check("oxts_poses Mercator east", abs(T[0, 3] - x) < 1e-6, f"{T[0, 3]:.3f} vs {x:.3f}")


def test_lead_time(rng):
    period, tau = 0.1, 0.012
    t = np.arange(300) * period
    a, b = np.sin(0.7 * (t + tau)) + 0.3 * np.sin(2.1 * (t + tau)), np.sin(0.7 * t) + 0.3 * np.sin(2.1 * t)
    est, sigma = kd.lead_time(np.diff(a), np.diff(b), period)
    check("lead_time recovers a 12 ms lead", abs(est - tau) < 1e-3, f"{1e3 * est:.2f} +- {1e3 * sigma:.2f} ms")


def test_deskew():
    delta = np.eye(4)
    delta[:3, 3] = [0.4, 0.0, 0.0]  # 0.4 m forward a scan, no rotation
    points = np.array([[0.0, 10.0, 0.0], [10.0, 0.0, 0.0], [0.0, -10.0, 0.0]])  # left, front, right
    out = deskew(points, delta, 1)
    expected = points + np.array([[-0.1, 0, 0], [0, 0, 0], [0.1, 0, 0]])  # a quarter scan before / after
    check("deskew by hand: a quarter scan before and after the forward instant", np.abs(out - expected).max() < 1e-12)


def test_kabsch(rng):
    Q = cv2.Rodrigues(np.array([0.01, -0.02, 0.3]))[0]
    a = rng.normal(size=(30, 3))
    check("kabsch recovers a rotation", np.abs(kabsch(a, a @ Q.T) - Q).max() < 1e-12)


def test_vertical_disparity_yaw(rng):
    """Matches projected through a right camera turned by a known yaw (cv2.projectPoints); the
    linear model must return that yaw."""
    K = np.array([[721.5377, 0, 609.5593], [0, 721.5377, 172.854], [0, 0, 1]])
    X = np.c_[rng.uniform(-15, 15, 4000), rng.uniform(-2, 3, 4000), rng.uniform(8, 60, 4000)]
    yaw = np.radians(0.3)
    left = cv2.projectPoints(X, np.zeros(3), np.zeros(3), K, None)[0].reshape(-1, 2)
    rvec = np.array([0.0, -yaw, 0.0])  # right_from_left rotation: the camera turned by +yaw
    tvec = cv2.Rodrigues(rvec)[0] @ np.array([-0.54, 0, 0])
    right = cv2.projectPoints(X, rvec, tvec, K, None)[0].reshape(-1, 2)
    ok = (left[:, 0] > 0) & (left[:, 0] < 1242) & (left[:, 1] > 0) & (left[:, 1] < 375)
    m = np.c_[left[ok], right[ok]]
    sol = np.linalg.lstsq(design(m, K, False), m[:, 3] - m[:, 1], rcond=None)[0]
    check("vertical-disparity model recovers a 0.3 deg yaw", abs(np.degrees(sol[1]) - 0.3) < 0.003,
          f"{np.degrees(sol[1]):+.4f} deg")


def test_bad_calibration():
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "calib_cam_to_cam.txt")
        with open(path, "w") as f:
            f.write("P_rect_00: 1 2 nan\n")
        try:
            kd.read_calib(path)
            check("non-finite calibration value is refused", False)
        except kd.DriveError as e:
            check("non-finite calibration value is refused, naming the file", path in str(e), str(e))


def test_extract_oxts_lag(rng):
    """Image yaw increments of a known heading, nav0's labels 37 ms late: the lag scan's minimum
    is at +37 ms (bench/kitti_extract_timing.py: -lag, -37 ms, is the offset to add)."""
    t_img = (np.arange(120) * 0.1e9).astype(np.int64)
    heading = lambda t: 0.2 * np.sin(t * 1e-9 / 1.3) + 0.05 * np.sin(t * 1e-9 / 0.4)  # noqa: E731
    inc = np.column_stack([t_img[:-1], t_img[1:], heading(t_img[1:]) - heading(t_img[:-1])])
    inc[:, 2] += rng.normal(0, 1e-5, len(inc))
    t_nav = (np.arange(0, 1200) * 0.01e9).astype(np.int64)
    nav = np.zeros((len(t_nav), 7))
    nav[:, 0] = t_nav
    nav[:, 6] = heading(t_nav - 37e6)  # the sample labelled t was taken at t - 37 ms
    rows = lag_scan(inc, nav, 100)
    best = rows[int(np.argmin([r[2] for r in rows]))]
    check("extract timing: OXTS lag", best[0] == 37 and abs(best[1] - 1) < 1e-3,
          f"(lag {best[0]:+.0f} ms, gain {best[1]:.5f}; expected +37 ms, 1)")


def test_extract_edge_points():
    """A row 10 m, 10 m, 20 m, 20 m at columns 2, 4, 6, 20: the jump between columns 4 and 6 marks
    the nearer (4); columns 6 and 20 are too far apart to be neighbours."""
    depth = np.zeros((3, 30), np.uint16)
    depth[1, [2, 4, 6, 20]] = [2560, 2560, 5120, 1000]
    pts = edge_points(depth)
    check("extract timing: edge points", pts.tolist() == [[1, 4]], f"({pts.tolist()})")


def main():
    rng = np.random.default_rng(5)
    test_extract_oxts_lag(rng)
    test_extract_edge_points()
    test_rotation_vector(rng)
    test_oxts_attitude()
    test_lead_time(rng)
    test_deskew()
    test_kabsch(rng)
    test_vertical_disparity_yaw(rng)
    test_bad_calibration()
    print(f"{len(PASSED)} passed, {len(FAILURES)} failed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
