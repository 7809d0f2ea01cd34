"""Reads a CALDIR's left/right.cameramodel with python3-mrcal and prints, as JSON per camera, what
tests/zhang/mrcal_model_test.cc checks: optimization_inputs present, the residual RMS at the stored
state (mrcal.optimizer_callback), how far a re-solve (mrcal.optimize) moves the state, and
mrcal.projection_uncertainty() ('worstdirection-stdev') at the given pixels and ranges, and how
well the model's valid_intrinsics_region matches the one mrcal computes.

usage: mrcal_model_check.py CALDIR 'x,y;x,y;...' 'range;range;...' [UNCERTAINTY_FACTOR]
  (range 'inf': at infinity; UNCERTAINTY_FACTOR: the first valid-intrinsics-region parameter, 1)
"""
import copy
import json
import os
import sys

import mrcal
import numpy as np


def residual_figures(oi):
    x = mrcal.optimizer_callback(**oi)[1]
    board = mrcal.residuals_chessboard(oi, residuals=x).reshape(-1, 2)
    weight = oi['observations_board'][..., 2].ravel()
    inlier = weight > 0
    return {'rms_x_px': float(np.sqrt(np.mean(x * x))),
            'rms_inlier_px': float(np.sqrt(np.sum(board[inlier] ** 2) / np.count_nonzero(inlier))),
            'inliers': int(np.count_nonzero(inlier))}


def resolve_change(oi):
    again = copy.deepcopy(oi)
    stats = mrcal.optimize(**again)
    return {'max_intrinsics_change': float(np.max(np.abs(again['intrinsics'] - oi['intrinsics']))),
            'max_frames_change': float(np.max(np.abs(again['frames_rt_toref'] -
                                                     oi['frames_rt_toref']))),
            'resolve_rms_px': float(stats['rms_reproj_error__pixels'])}


def region_agreement(model, factor):
    """Intersection over union, on the imager's pixel grid, of the model's valid-intrinsics region
    and the one mrcal-calibrate-cameras computes (parameters factor 0.5 1.5 3 0; its default
    factor is 1)."""
    from matplotlib.path import Path
    oi = model.optimization_inputs()
    x = mrcal.optimizer_callback(**oi, no_jacobian=True, no_factorization=True)[1]
    sigma = np.std(mrcal.residuals_chessboard(oi, residuals=x).ravel())
    theirs = mrcal.calibration._compute_valid_intrinsics_region(model, factor * sigma, 0.5,
                                                                1.5 * sigma,
                                                                3, 0)
    ours = model.valid_intrinsics_region()
    if ours is None:
        return {'region_iou': 0.0, 'region_points': -1, 'region_fraction': 0.0}
    if len(ours) < 4 or len(theirs) < 4:  # both empty: they agree
        return {'region_iou': float(len(ours) == len(theirs)), 'region_points': len(ours),
                'region_fraction': 0.0}
    W, H = model.imagersize()
    grid = np.stack(np.meshgrid(np.arange(W), np.arange(H)), axis=-1).reshape(-1, 2)
    a = Path(ours).contains_points(grid)
    b = Path(theirs).contains_points(grid)
    return {'region_iou': float(np.count_nonzero(a & b) / max(1, np.count_nonzero(a | b))),
            'region_points': len(ours), 'region_fraction': float(np.mean(a))}


def uncertainties(model, pixels, ranges):
    out = []
    for q in pixels:
        v = mrcal.unproject(np.array(q, dtype=float), *model.intrinsics(), normalize=True)
        for r in ranges:
            at_infinity = not np.isfinite(r)
            p = v if at_infinity else v * r
            s = mrcal.projection_uncertainty(p, model=model, atinfinity=at_infinity,
                                             what='worstdirection-stdev')
            out.append(float(s))
    return out


def main():
    caldir = sys.argv[1]
    pixels = [[float(c) for c in q.split(',')] for q in sys.argv[2].split(';')]
    ranges = [float(r) for r in sys.argv[3].split(';')]
    factor = float(sys.argv[4]) if len(sys.argv) > 4 else 1.0
    result = {}
    for name in ('left', 'right'):
        path = os.path.join(caldir, name + '.cameramodel')
        if not os.path.exists(path):
            continue
        model = mrcal.cameramodel(path)
        oi = model.optimization_inputs()
        entry = {'has_optimization_inputs': oi is not None}
        if oi is not None:
            icam = model.icam_intrinsics()
            entry['icam_intrinsics'] = icam
            entry['intrinsics_match'] = bool(np.array_equal(oi['intrinsics'][icam],
                                                            model.intrinsics()[1]))
            entry.update(region_agreement(model, factor))
            entry.update(residual_figures(oi))
            entry.update(resolve_change(oi))
            entry['uncertainty_px'] = uncertainties(model, pixels, ranges)
        result[name] = entry
    print(json.dumps(result))


main()
