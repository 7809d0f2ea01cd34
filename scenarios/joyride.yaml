# joyride: open water with a distant shoreline (650-900 m); the target boat runs in front of the
# slowly moving ferry (0.5 m/s) in many directions at 25-155 m and up to 7 m/s.
# 100 stereo pairs at 2 Hz.
name: joyride
description: target boat moving in front of the cameras in many directions in open water, 100 pairs
kind: sea
rig: rig.yaml
rig_perturbation: {right_yaw_deg: 0.05, right_focal_scale: 1.003}
timing: {start_unix_s: 1700021600, frame_rate_hz: 2.0, frames: 100, nav_rate_hz: 50, target_rate_hz: 10}
image: {supersample: 2, blur_sigma_px: 0.5, read_noise_dn: 1.5, exposure: 1.0}
ownship:
  waypoints:
    - {t_s: 0, ned_m: [0.0, 0.0, 0], yaw_deg: 0}
    - {t_s: 49.5, ned_m: [24.8, 0.0, 0], yaw_deg: 0}
  roll_amp_deg: 1.5
  roll_period_s: 6.5
  pitch_amp_deg: 0.4
  pitch_period_s: 4.7
  heave_amp_m: 0.05
  yaw_amp_deg: 0.3
sea: {albedo: 0.16, wave_contrast: 0.09, wave_length_m: 3.0, wave_speed_mps: 1.2, glint_rate: 1.0}
sky: {horizon: 0.9, zenith: 0.6, cloud_contrast: 0.06, wind_mps: [4, 1.5]}
boxes:
  - {center_ned_m: [699.0, -485.2, -8.98], size_m: [29.9, 29.6, 15.0], yaw_deg: 3.4, texture: foliage, texel_m: 0.08, seed: 600}
  - {center_ned_m: [730.9, -448.9, -15.95], size_m: [23.4, 32.8, 28.9], yaw_deg: -0.5, texture: foliage, texel_m: 0.08, seed: 601}
  - {center_ned_m: [821.4, -420.3, -10.05], size_m: [29.9, 20.4, 17.1], yaw_deg: -1.8, texture: foliage, texel_m: 0.08, seed: 602}
  - {center_ned_m: [679.0, -385.2, -10.48], size_m: [20.6, 39.6, 18.0], yaw_deg: 3.7, texture: foliage, texel_m: 0.08, seed: 603}
  - {center_ned_m: [745.2, -348.4, -11.78], size_m: [35.8, 32.7, 20.6], yaw_deg: -4.8, texture: foliage, texel_m: 0.08, seed: 604}
  - {center_ned_m: [869.8, -317.6, -5.77], size_m: [24.7, 26.4, 8.5], yaw_deg: -3.6, texture: foliage, texel_m: 0.08, seed: 605}
  - {center_ned_m: [824.0, -288.3, -10.41], size_m: [33.1, 30.7, 17.8], yaw_deg: 3.1, texture: foliage, texel_m: 0.08, seed: 606}
  - {center_ned_m: [780.6, -251.1, -7.69], size_m: [23.6, 32.1, 12.4], yaw_deg: -4.9, texture: foliage, texel_m: 0.08, seed: 607}
  - {center_ned_m: [731.5, -215.5, -7.47], size_m: [26.9, 32.9, 11.9], yaw_deg: 2.0, texture: foliage, texel_m: 0.08, seed: 608}
  - {center_ned_m: [766.3, -180.5, -13.82], size_m: [35.8, 30.4, 24.6], yaw_deg: 4.1, texture: foliage, texel_m: 0.08, seed: 609}
  - {center_ned_m: [697.0, -145.2, -13.45], size_m: [29.1, 38.3, 23.9], yaw_deg: 1.3, texture: foliage, texel_m: 0.08, seed: 610}
  - {center_ned_m: [887.8, -108.3, -11.76], size_m: [35.9, 24.4, 20.5], yaw_deg: 4.4, texture: foliage, texel_m: 0.08, seed: 611}
  - {center_ned_m: [848.7, -77.4, -7.75], size_m: [36.4, 31.3, 12.5], yaw_deg: 1.4, texture: foliage, texel_m: 0.08, seed: 612}
  - {center_ned_m: [914.9, -47.2, -15.40], size_m: [39.5, 20.3, 27.8], yaw_deg: 0.4, texture: foliage, texel_m: 0.08, seed: 613}
  - {center_ned_m: [877.4, -20.6, -15.51], size_m: [27.0, 23.0, 28.0], yaw_deg: -4.2, texture: foliage, texel_m: 0.08, seed: 614}
  - {center_ned_m: [782.1, 8.2, -13.95], size_m: [20.6, 28.8, 24.9], yaw_deg: 3.1, texture: foliage, texel_m: 0.08, seed: 615}
  - {center_ned_m: [751.6, 40.9, -7.40], size_m: [35.8, 35.0, 11.8], yaw_deg: -3.6, texture: foliage, texel_m: 0.08, seed: 616}
  - {center_ned_m: [876.9, 73.7, -13.46], size_m: [33.8, 27.9, 23.9], yaw_deg: 4.5, texture: foliage, texel_m: 0.08, seed: 617}
  - {center_ned_m: [720.6, 110.2, -6.45], size_m: [30.5, 38.7, 9.9], yaw_deg: -2.1, texture: foliage, texel_m: 0.08, seed: 618}
  - {center_ned_m: [876.5, 149.6, -11.25], size_m: [31.2, 31.0, 19.5], yaw_deg: -1.9, texture: foliage, texel_m: 0.08, seed: 619}
  - {center_ned_m: [720.6, 185.7, -15.41], size_m: [37.0, 36.1, 27.8], yaw_deg: 4.7, texture: foliage, texel_m: 0.08, seed: 620}
  - {center_ned_m: [799.0, 221.8, -7.71], size_m: [30.1, 29.3, 12.4], yaw_deg: 1.1, texture: foliage, texel_m: 0.08, seed: 621}
  - {center_ned_m: [768.2, 256.7, -11.18], size_m: [36.0, 39.2, 19.4], yaw_deg: 0.6, texture: foliage, texel_m: 0.08, seed: 622}
  - {center_ned_m: [798.8, 295.7, -6.22], size_m: [28.3, 32.3, 9.4], yaw_deg: 4.6, texture: foliage, texel_m: 0.08, seed: 623}
  - {center_ned_m: [696.1, 328.3, -10.70], size_m: [28.7, 21.7, 18.4], yaw_deg: 3.2, texture: foliage, texel_m: 0.08, seed: 624}
  - {center_ned_m: [714.0, 358.1, -8.99], size_m: [32.4, 26.9, 15.0], yaw_deg: 4.3, texture: foliage, texel_m: 0.08, seed: 625}
  - {center_ned_m: [710.8, 390.0, -5.75], size_m: [24.5, 34.5, 8.5], yaw_deg: 1.9, texture: foliage, texel_m: 0.08, seed: 626}
  - {center_ned_m: [693.5, 421.4, -12.32], size_m: [34.6, 23.9, 21.6], yaw_deg: -3.8, texture: foliage, texel_m: 0.08, seed: 627}
  - {center_ned_m: [797.0, 447.3, -7.68], size_m: [28.7, 21.3, 12.4], yaw_deg: -1.2, texture: foliage, texel_m: 0.08, seed: 628}
  - {center_ned_m: [717.4, 474.8, -7.26], size_m: [32.6, 28.2, 11.5], yaw_deg: 1.4, texture: foliage, texel_m: 0.08, seed: 629}
  - {center_ned_m: [876.5, 510.5, -12.23], size_m: [24.7, 36.3, 21.5], yaw_deg: 2.4, texture: foliage, texel_m: 0.08, seed: 630}
targets:
  - name: target0
    size_m: [5.0, 2.0, 1.5]
    antenna_m: [0.5, 0.0, -2.2]
    trajectory:
      waypoints:
        - {t_s: 0, ned_m: [40.0, 0.0, -0.25]}
        - {t_s: 7, ned_m: [93.5, 30.0, -0.25]}
        - {t_s: 15, ned_m: [157.5, -40.0, -0.25]}
        - {t_s: 23, ned_m: [71.5, -20.0, -0.25]}
        - {t_s: 30, ned_m: [40.0, 8.0, -0.25]}
        - {t_s: 38, ned_m: [89.0, 30.0, -0.25]}
        - {t_s: 45, ned_m: [142.5, 0.0, -0.25]}
        - {t_s: 49.5, ned_m: [124.8, -15.0, -0.25]}
      roll_amp_deg: 2.0
      roll_period_s: 4.0
      pitch_amp_deg: 1.0
      pitch_period_s: 3.3
