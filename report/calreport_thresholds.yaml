# Thresholds of the reference-calibration verdict (report/make_calreport.py; how to read them:
# docs/reference-calibration.md "The calibration report"). `stereocal calibrate --thresholds FILE`
# and `stereocal report --cal CALDIR --thresholds FILE` exit 3 when a check fails; without
# --thresholds this file decides the verdict shown, and the command still exits 0. Every key is
# required; a copy with other values is how a site sets its own.
format: stereocal-calreport-thresholds/1
# RMS reprojection error per camera over the corners the solve kept (px, sqrt(mean |e|^2)).
max_rms_px: 0.3
# Share of the detected corners the solve removed as outliers.
max_outlier_fraction: 0.05
# A view whose RMS exceeds this factor times its camera's RMS is named (a warning, not a failure).
outlier_view_rms_factor: 2.5
# Coverage: corners counted on a [columns, rows] grid over each imager; in each of the 3 x 3
# regions (top-left ... bottom-right) at least this share of the cells must hold a corner.
coverage_grid: [8, 6]
min_region_coverage: 0.5
# Projection uncertainty (mrcal.projection_uncertainty, worst direction, 1-sigma) at this
# distance (10, 50, or null for infinity): its maximum within each region, at most max_uncertainty_px.
uncertainty_distance_m: 50
max_uncertainty_px: 0.5
# mrcal's valid-intrinsics region must cover at least this share of each imager.
min_valid_region_fraction: 0.0
# 1-sigma of the relative rotation (each of roll, pitch, yaw) and of the baseline.
max_rotation_sigma_deg: 0.01
max_baseline_sigma_mm: 2.0
# With --compare: the median projection difference to the earlier reference, per camera (px).
max_compare_median_px: 0.2
