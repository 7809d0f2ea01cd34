# Default alert thresholds of `stereocal nightly` (docs/nightly.md, "Alerts"). Copy this file,
# edit it and pass it with --thresholds FILE. Metric names are those of history.jsonl's
# "metrics" (docs/nightly.md lists them); a limit key may use shell wildcards (* ?).
format: stereocal-nightly-thresholds/1

# A figure whose absolute value exceeds its limit raises a threshold alert (exit code 3).
limits:
  # selfcal rig minus the onshore reference: a rig that moved since the reference was made.
  # The simulated sea presets move the right camera by 0.05 deg and +0.3 % focal, which must
  # not alert; a knock of a few tenths of a degree must.
  yaw_change_deg: 0.2
  pitch_change_deg: 0.2
  roll_change_deg: 0.2
  focal_change_left_pct: 1.0
  focal_change_right_pct: 1.0
  # The epipolar method's rig change when it runs beside SRE (method both), the same limits.
  epipolar_*_change_deg: 0.2
  epipolar_focal_change_*_pct: 1.0
  # Median vertical disparity after rectification, per calibration (a good calibration leaves a
  # few hundredths of a pixel; 0.5 px starts to cost SGBM matches).
  rect_median_abs_dy_px.reference: 0.5
  rect_median_abs_dy_px.selfcal: 0.5
  # Depth bias against the target's GNSS per range bin, in units of the combined 1-sigma
  # sqrt(sigma_Z^2 + sigma_GNSS^2) of that bin (eval's depth band).
  depth_bias_sigmas.reference.*: 3.0
  depth_bias_sigmas.selfcal.*: 3.0

# Alert when selfcal wrote `accepted: false` into calibration.json (older selfcal versions do not
# write the flag; then nothing is judged).
require_accepted: true

# Health: alert when keeping the reference instead of an accepted selfcal calibration costs more
# than max_depth_error_m of depth at range_m (the record's `health`: Z^2 |dyaw| / B plus
# Z |common focal change|, docs/nightly.md "Health"). Off unless given, e.g.
# health: {range_m: 100, max_depth_error_m: 5.0}

# Trend alert: a session's figure compared with the nightly medians of the last `nights` nights
# before this one: robust z = (value - median) / max(1.4826 * MAD, mad_floor). |z| > robust_z
# alerts. Fewer than `min_nights` earlier nights: no trend alert for that figure.
trend:
  nights: 7
  min_nights: 3
  robust_z: 4.0
  metrics: [yaw_change_deg, pitch_change_deg, focal_change_left_pct, focal_change_right_pct,
            rect_median_abs_dy_px.selfcal]
  # The MAD of a few identical nights is 0, which would make any change infinitely many sigmas;
  # the floor is the smallest spread taken seriously (about the selfcal 1-sigma of each figure).
  mad_floor:
    yaw_change_deg: 0.005
    pitch_change_deg: 0.005
    focal_change_left_pct: 0.05
    focal_change_right_pct: 0.05
    rect_median_abs_dy_px.selfcal: 0.005
