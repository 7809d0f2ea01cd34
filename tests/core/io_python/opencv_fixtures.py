#!/usr/bin/python3
# Writes OpenCV YAML calibration files with Python's cv2.FileStorage, the way other tools write
# them, for the OpenCV-interop tests of stereocal's reader:
#   opencv_fixtures.py OUTDIR
# The values are the ones tests/core/opencv_interop_test.cc expects (K1, D1, K2, D2, R, T below).
#   size_1x2.yml      image_size as a numpy array [[w, h]] (a 1x2 opencv-matrix), T in metres
#   size_2x1.yml      image_size as [[w], [h]] (2x1), T in metres
#   calib_sample.yml  samples/cpp/calibration.cpp's layout: image_width, image_height,
#                     camera_matrix, distortion_coefficients (one camera)
#   stereo_mm.yml     samples/cpp/stereo_calib.cpp's layout: no image size, T in millimetres
#   ambiguous.yml     no size issue, but |T| = 3 (metres or millimetres?)
import os
import sys

import cv2
import numpy as np

W, H = 1224, 1024
K1 = np.array([[1238.5, 0, 611.25], [0, 1239.75, 512.5], [0, 0, 1]])
D1 = np.array([[-0.39, 0.21, 0.0012, -0.0009, -0.095]])
K2 = np.array([[1240.125, 0, 615.5], [0, 1241.0, 508.25], [0, 0, 1]])
D2 = np.array([[-0.4, 0.22, 0.001, -0.002]])
R, _ = cv2.Rodrigues(np.array([[0.0123], [-0.0456], [0.00789]]))
T_M = np.array([[-1.8012], [0.0123], [-0.0234]])


def write(path, entries):
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    for key, value in entries:
        fs.write(key, value)
    fs.release()


def stereo(T):
    return [("M1", K1), ("D1", D1), ("M2", K2), ("D2", D2), ("R", R), ("T", T)]


out = sys.argv[1]
write(os.path.join(out, "size_1x2.yml"), [("image_size", np.array([[W, H]]))] + stereo(T_M))
write(os.path.join(out, "size_2x1.yml"), [("image_size", np.array([[W], [H]]))] + stereo(T_M))
write(os.path.join(out, "calib_sample.yml"),
      [("calibration_time", "Thu Dec 17 04:20:03 2026"), ("nframes", 20), ("image_width", W),
       ("image_height", H), ("board_width", 9), ("board_height", 6), ("square_size", 25.0),
       ("flags", 0), ("camera_matrix", K1), ("distortion_coefficients", D1),
       ("avg_reprojection_error", 0.21)])
write(os.path.join(out, "stereo_mm.yml"), stereo(T_M * 1000.0))
write(os.path.join(out, "ambiguous.yml"),
      [("image_size", np.array([[W, H]]))] + stereo(np.array([[-3.0], [0.0], [0.0]])))
