#!/usr/bin/python3
# Loads a .cameramodel with python3-mrcal and prints, one value per line with repr() precision:
#   lensmodel, imagersize, intrinsics, extrinsics (rt_cam_ref), then mrcal.project() of the points
#   in POINTS_FILE (x y z per line). Used by tests/core/calibration_io_test.cc.
import sys

import mrcal
import numpy as np

model = mrcal.cameramodel(sys.argv[1])
lensmodel, intrinsics = model.intrinsics()
print("lensmodel", lensmodel)
print("imagersize", *[int(x) for x in model.imagersize()])
print("intrinsics", *[repr(float(x)) for x in intrinsics])
print("extrinsics", *[repr(float(x)) for x in model.extrinsics_rt_fromref()])
if len(sys.argv) > 2:
    points = np.loadtxt(sys.argv[2], ndmin=2)
    q = mrcal.project(points, lensmodel, intrinsics)
    for row in np.atleast_2d(q):
        print("q", repr(float(row[0])), repr(float(row[1])))
