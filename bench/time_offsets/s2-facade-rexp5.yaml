# A copy of the preset with one timing key added (bench/bench_time_offsets.sh, docs/selfcal.md "Time offsets").
# s2-facade (thesis sequence 2): the ferry moves sideways (heading north, crabbing east at
# 1.5 m/s) along a row of facades 45-80 m away behind a quay 38.5 m away; water fills the lower
# part of the frames. 147 stereo pairs at 1 Hz: consecutive epochs are 1.5 m apart.
# A target boat runs between the ferry and the quay at 16-30 m.
name: s2-facade
description: ferry moving sideways along a facade at 40-80 m, water in the lower part, 147 pairs
kind: sea
rig: ../../scenarios/rig.yaml
rig_perturbation: {right_yaw_deg: 0.05, right_focal_scale: 1.003}
timing: {start_unix_s: 1700003600, frame_rate_hz: 1.0, frames: 147, nav_rate_hz: 50, target_rate_hz: 10, right_exposure_delay_ms: 5}
image: {supersample: 2, blur_sigma_px: 0.5, read_noise_dn: 1.5, exposure: 1.0}
ownship:
  waypoints:
    - {t_s: 0, ned_m: [0, 0, 0], yaw_deg: 0}
    - {t_s: 73, ned_m: [-4, 109.5, 0], yaw_deg: 1.0}
    - {t_s: 146, ned_m: [-2, 219, 0], yaw_deg: -0.5}
  roll_amp_deg: 0.8
  roll_period_s: 6.5
  pitch_amp_deg: 0.4
  pitch_period_s: 4.7
  heave_amp_m: 0.05
  yaw_amp_deg: 0.3
sea: {albedo: 0.16, wave_contrast: 0.07, wave_length_m: 3.0, wave_speed_mps: 1.2, glint_rate: 1.0}
sky: {horizon: 0.9, zenith: 0.6, cloud_contrast: 0.06, wind_mps: [4, 1.5]}
boxes:
  # Quay (top 1.5 m above the water), the facades stand on it.
  - {center_ned_m: [58.5, 130, 0.25], size_m: [40, 460, 3.5], texture: concrete, texel_m: 0.04, seed: 300}
  - {center_ned_m: [74.9, -76.0, -11.56], size_m: [14, 28.0, 20.1], yaw_deg: 3.5, texture: facade, seed: 200}
  - {center_ned_m: [65.0, -42.6, -6.22], size_m: [14, 32.8, 9.4], yaw_deg: 3.5, texture: facade, seed: 201}
  - {center_ned_m: [65.1, -7.2, -6.85], size_m: [14, 32.4, 10.7], yaw_deg: -2.0, texture: facade, seed: 202}
  - {center_ned_m: [57.5, 25.0, -6.10], size_m: [14, 27.2, 9.2], yaw_deg: -1.8, texture: facade, seed: 203}
  - {center_ned_m: [74.9, 57.4, -7.20], size_m: [14, 30.3, 11.4], yaw_deg: -2.9, texture: facade, seed: 204}
  - {center_ned_m: [77.1, 85.2, -6.01], size_m: [14, 20.0, 9.0], yaw_deg: -2.3, texture: facade, seed: 205}
  - {center_ned_m: [59.7, 113.3, -12.54], size_m: [14, 33.7, 22.1], yaw_deg: 3.7, texture: facade, seed: 206}
  - {center_ned_m: [79.2, 147.0, -7.54], size_m: [14, 28.8, 12.1], yaw_deg: 1.5, texture: facade, seed: 207}
  - {center_ned_m: [61.8, 181.5, -8.24], size_m: [14, 32.3, 13.5], yaw_deg: -2.7, texture: facade, seed: 208}
  - {center_ned_m: [69.1, 208.2, -8.26], size_m: [14, 19.0, 13.5], yaw_deg: -4.0, texture: facade, seed: 209}
  - {center_ned_m: [75.6, 232.2, -8.32], size_m: [14, 23.4, 13.6], yaw_deg: -0.2, texture: facade, seed: 210}
  - {center_ned_m: [52.7, 258.4, -11.29], size_m: [14, 25.7, 19.6], yaw_deg: 3.8, texture: facade, seed: 211}
  - {center_ned_m: [51.5, 286.8, -12.34], size_m: [14, 30.0, 21.7], yaw_deg: 2.3, texture: facade, seed: 212}
  - {center_ned_m: [52.4, 317.2, -6.07], size_m: [14, 27.3, 9.1], yaw_deg: -2.6, texture: facade, seed: 213}
  - {center_ned_m: [78.9, 345.3, -11.67], size_m: [14, 21.1, 20.3], yaw_deg: 3.5, texture: facade, seed: 214}
  # Containers and a warehouse on the quay.
  - {center_ned_m: [44, 140, -2.8], size_m: [2.5, 12.2, 2.6], yaw_deg: 0, texture: container, seed: 301}
  - {center_ned_m: [45, 60, -2.8], size_m: [2.5, 12.2, 2.6], yaw_deg: 5, texture: container, seed: 302}
targets:
  - name: target0
    size_m: [5.0, 2.0, 1.5]
    antenna_m: [0.5, 0.0, -2.2]
    trajectory:
      waypoints:
        - {t_s: 0, ned_m: [22, 5, -0.25]}
        - {t_s: 40, ned_m: [18, 55, -0.25]}
        - {t_s: 80, ned_m: [30, 130, -0.25]}
        - {t_s: 120, ned_m: [16, 185, -0.25]}
        - {t_s: 146, ned_m: [25, 225, -0.25]}
      roll_amp_deg: 2.0
      roll_period_s: 4.0
      pitch_amp_deg: 1.0
      pitch_period_s: 3.3
