#!/usr/bin/python3
"""Detected chessboard corners against their true projections (simulated onshore sessions).

    bench/corner_errors.py SESSION CALDIR

Reads CALDIR/corners.vnl (what `stereocal calibrate` detected) and projects the board points
(SESSION/truth/board.yaml) through the true board poses (truth/board_poses.csv, cam0_from_board)
and the true cameras with mrcal, independently of stereocal. Prints the RMS error per coordinate,
its mean, and the spread of the per-image mean error (independent errors would give RMS /
sqrt(corners per image); a larger spread means errors that follow the board's pose).
"""
import collections
import sys

import mrcal
import numpy as np
import yaml


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    sess, cal = sys.argv[1:3]
    tru = [mrcal.cameramodel(f"{sess}/truth/{n}.cameramodel") for n in ("left", "right")]
    P = np.array(yaml.safe_load(open(f"{sess}/truth/board.yaml"))["points_m"], float)
    poses = {}
    for line in open(f"{sess}/truth/board_poses.csv"):
        if not line.startswith("#"):
            f = line.strip().split(",")
            poses[f[0]] = np.array(list(map(float, f[1:])))
    det = collections.defaultdict(list)
    for line in open(f"{cal}/corners.vnl"):
        f = line.split()
        if not line.startswith("#") and f[1] != "-":
            det[f[0]].append((float(f[1]), float(f[2])))
    right_from_left = mrcal.compose_Rt(tru[1].extrinsics_Rt_fromref(), tru[0].extrinsics_Rt_toref())
    errors, means = [], {0: [], 1: []}
    for path, pts in det.items():
        cam = 0 if "/cam0/" in path else 1
        pc = mrcal.transform_point_Rt(mrcal.Rt_from_rt(poses[path.split("/")[-1].split(".")[0]]), P)
        if cam == 1:
            pc = mrcal.transform_point_Rt(right_from_left, pc)
        q = mrcal.project(pc, *tru[cam].intrinsics())
        d = np.array(pts)
        # Nearest true projection: the detectors' corner order is ambiguous by 180 degrees.
        e = d - q[np.argmin(((d[:, None] - q[None]) ** 2).sum(-1), axis=1)]
        errors.append(e)
        means[cam].append(e.mean(0))
    E = np.concatenate(errors)
    n_per_image = len(E) / len(errors)
    rms = np.sqrt((E ** 2).mean(0))
    print(f"corners {len(E)} in {len(errors)} images: RMS per coordinate x {rms[0]:.4f} y {rms[1]:.4f} px, "
          f"mean x {E.mean(0)[0]:+.4f} y {E.mean(0)[1]:+.4f} px")
    for cam in (0, 1):
        m = np.array(means[cam])
        if len(m):
            print(f"cam{cam}: spread of the per-image mean error x {m.std(0)[0]:.4f} y {m.std(0)[1]:.4f} px "
                  f"(independent errors: {rms[0] / np.sqrt(n_per_image):.4f} / {rms[1] / np.sqrt(n_per_image):.4f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
