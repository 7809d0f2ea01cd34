#!/usr/bin/python3
# Writes a .cameramodel with python3-mrcal's own writer:
#   mrcal_write.py OUT LENSMODEL W H rt0..rt5 intrinsics...
# then prints what python3-mrcal reads back from OUT (same format as mrcal_project.py), so a test
# compares our reader with mrcal's on a file mrcal wrote.
import sys

import mrcal
import numpy as np

out, lensmodel, w, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rt = np.array([float(x) for x in sys.argv[5:11]])
intrinsics = np.array([float(x) for x in sys.argv[11:]])
m = mrcal.cameramodel(intrinsics=(lensmodel, intrinsics), imagersize=(w, h),
                      extrinsics_rt_fromref=rt)
m.write(out, note="written by python3-mrcal for stereocal's reader test")
back = mrcal.cameramodel(out)
print("intrinsics", *[repr(float(x)) for x in back.intrinsics()[1]])
print("extrinsics", *[repr(float(x)) for x in back.extrinsics_rt_fromref()])
