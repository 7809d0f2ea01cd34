# Default suite of `stereocal regress` (docs/regression.md). Paths are relative to this file.
# Baseline: ../baselines/disparity.json (recorded by `stereocal regress --update`, never by hand).
#
# Simulated sessions are rendered on first use into the cache (BUILD/regress-cache); `reference`
# is the onshore preset calibrated by `stereocal calibrate`, also cached.
reference: {preset: onshore, seed: 1, frames: 10}

cases:
  # Middlebury 2001 (tests/data/middlebury), OpenCV's stereo-test settings for a grey pair.
  - name: tsukuba
    left: ../data/middlebury/tsukuba/im3.png
    right: ../data/middlebury/tsukuba/im4.png
    gt: ../data/middlebury/tsukuba/disp3.pgm
    gt_scale: 16
    border_px: 10
    sgbm: {min_disparity: 0, num_disparities: 16, block_size: 5, p1: 200, p2: 800,
           uniqueness_ratio: 10, speckle_window: 100, speckle_range: 2,
           disp12_max_diff: 1, pre_filter_cap: 63, mode: sgbm}
  - name: venus
    left: ../data/middlebury/venus/im2.png
    right: ../data/middlebury/venus/im6.png
    gt: ../data/middlebury/venus/disp2.pgm
    gt_scale: 8
    border_px: 10
    sgbm: {min_disparity: 0, num_disparities: 32, block_size: 5, p1: 200, p2: 800,
           uniqueness_ratio: 10, speckle_window: 100, speckle_range: 2,
           disp12_max_diff: 1, pre_filter_cap: 63, mode: sgbm}

  # The calibration -> rectification -> disparity path on simulated sessions (eval's SGBM
  # settings). s2-facade: facades at 40-80 m, water below, the target boat at 21 m.
  - name: s2-facade-truth
    session: {preset: s2-facade, seed: 1, frames: 2}
    calibration: truth
  - name: s2-facade-reference
    session: {preset: s2-facade, seed: 1, frames: 2}
    calibration: reference
  # traffic-approach's first frame: the target boat coming head-on at 198 m, right of the centre
  # (traffic-crossing's first frame has it at the left edge, in the columns SGBM does not search).
  - name: traffic-approach-truth
    session: {preset: traffic-approach, seed: 1, frames: 1}
    calibration: truth
