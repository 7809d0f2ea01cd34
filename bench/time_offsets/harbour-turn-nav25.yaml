# A copy of the preset with one timing key added (bench/bench_time_offsets.sh, docs/selfcal.md "Time offsets").
# harbour-turn: the ferry's normal operation. It leaves along a harbour basin heading north at
# 2.5 m/s (facades 45-60 m to port, 190-280 m ahead), turns 90 degrees to starboard in 30 s and
# runs east towards the basin's east end (facades 110-180 m ahead, the north row 140 m to port).
# The sea rig differs from the onshore rig in yaw, pitch and roll of the right camera and in both
# cameras' focal lengths. 90 stereo pairs at 1 Hz: consecutive epochs are 2.5 m apart.
name: harbour-turn
description: forward motion along a harbour basin with a 90 degree turn, rig changed in yaw, pitch, roll and both focal lengths, 90 pairs
kind: sea
rig: ../../scenarios/rig.yaml
rig_perturbation:
  right_yaw_deg: 0.05
  right_pitch_deg: 0.03
  right_roll_deg: -0.04
  right_focal_scale: 1.003
  left_focal_scale: 0.998
timing: {start_unix_s: 1700028800, frame_rate_hz: 1.0, frames: 90, nav_rate_hz: 50, target_rate_hz: 10, nav_clock_offset_ms: 25}
image: {supersample: 2, blur_sigma_px: 0.5, read_noise_dn: 1.5, exposure: 1.0}
ownship:
  waypoints:
    - {t_s: 0, ned_m: [0, 0, 0], yaw_deg: 0}
    - {t_s: 35, ned_m: [87.5, 0, 0], yaw_deg: 0}
    - {t_s: 50, ned_m: [121, 14, 0], yaw_deg: 45}
    - {t_s: 65, ned_m: [134, 48, 0], yaw_deg: 90}
    - {t_s: 89, ned_m: [134, 108, 0], yaw_deg: 90}
  roll_amp_deg: 0.8
  roll_period_s: 6.5
  pitch_amp_deg: 0.4
  pitch_period_s: 4.7
  heave_amp_m: 0.05
  yaw_amp_deg: 0.3
sea: {albedo: 0.16, wave_contrast: 0.07, wave_length_m: 3.0, wave_speed_mps: 1.2, glint_rate: 1.0}
sky: {horizon: 0.9, zenith: 0.6, cloud_contrast: 0.06, wind_mps: [4, 1.5]}
boxes:
  # West quay and its facades (to port while heading north).
  - {center_ned_m: [130, -40, 0.25], size_m: [300, 12, 3.5], texture: concrete, texel_m: 0.04, seed: 700}
  - {center_ned_m: [20, -52, -6.5], size_m: [34, 14, 10], texture: facade, seed: 701}
  - {center_ned_m: [60, -54, -8.0], size_m: [36, 14, 13], yaw_deg: 2.0, texture: facade, seed: 702}
  - {center_ned_m: [100, -51, -5.8], size_m: [32, 14, 8.6], yaw_deg: -1.5, texture: facade, seed: 703}
  - {center_ned_m: [140, -55, -10.0], size_m: [36, 14, 17], yaw_deg: 1.0, texture: facade, seed: 704}
  - {center_ned_m: [180, -52, -7.0], size_m: [34, 14, 11], yaw_deg: -2.5, texture: facade, seed: 705}
  - {center_ned_m: [220, -54, -9.0], size_m: [36, 14, 15], texture: facade, seed: 706}
  # North end of the basin: quay and facades across the bow, later to port.
  - {center_ned_m: [262, 85, 0.25], size_m: [12, 290, 3.5], texture: concrete, texel_m: 0.04, seed: 710}
  - {center_ned_m: [275, -20, -9.5], size_m: [14, 40, 16], yaw_deg: 1.5, texture: facade, seed: 711}
  - {center_ned_m: [278, 25, -7.0], size_m: [14, 38, 11], yaw_deg: -2.0, texture: facade, seed: 712}
  - {center_ned_m: [274, 68, -11.0], size_m: [14, 42, 19], yaw_deg: 2.5, texture: facade, seed: 713}
  - {center_ned_m: [277, 112, -8.0], size_m: [14, 36, 13], texture: facade, seed: 714}
  - {center_ned_m: [275, 155, -10.5], size_m: [14, 40, 18], yaw_deg: -1.0, texture: facade, seed: 715}
  - {center_ned_m: [278, 200, -7.5], size_m: [14, 38, 12], yaw_deg: 3.0, texture: facade, seed: 716}
  # East end: quay and facades ahead after the turn.
  - {center_ned_m: [150, 218, 0.25], size_m: [250, 12, 3.5], texture: concrete, texel_m: 0.04, seed: 720}
  - {center_ned_m: [90, 230, -8.5], size_m: [36, 14, 14], yaw_deg: 1.0, texture: facade, seed: 721}
  - {center_ned_m: [130, 233, -11.0], size_m: [34, 14, 19], yaw_deg: -2.0, texture: facade, seed: 722}
  - {center_ned_m: [170, 229, -7.0], size_m: [38, 14, 11], yaw_deg: 2.0, texture: facade, seed: 723}
  - {center_ned_m: [210, 232, -9.5], size_m: [34, 14, 16], texture: facade, seed: 724}
  - {center_ned_m: [250, 230, -8.0], size_m: [36, 14, 13], yaw_deg: -1.5, texture: facade, seed: 725}
  # Containers on the west quay.
  - {center_ned_m: [80, -42, -2.8], size_m: [12.2, 2.5, 2.6], texture: container, seed: 730}
  - {center_ned_m: [160, -41, -2.8], size_m: [12.2, 2.5, 2.6], yaw_deg: 4, texture: container, seed: 731}
targets:
  - name: target0
    size_m: [5.0, 2.0, 1.5]
    antenna_m: [0.5, 0.0, -2.2]
    trajectory:
      waypoints:
        - {t_s: 0, ned_m: [70, 10, -0.25]}
        - {t_s: 35, ned_m: [170, 20, -0.25]}
        - {t_s: 60, ned_m: [200, 90, -0.25]}
        - {t_s: 89, ned_m: [170, 180, -0.25]}
      roll_amp_deg: 2.0
      roll_period_s: 4.0
      pitch_amp_deg: 1.0
      pitch_period_s: 3.3
