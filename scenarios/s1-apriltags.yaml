# s1-apriltags (thesis sequence 1): the ferry moves sideways while heading towards six AprilTag
# boards (2 x 2 tag36h11 tags of 1.2 m) standing on a quay 160 m ahead; low warehouses behind, so
# the top of the frames is sky and the bottom sea. Heading north, moving 0.9 m/s north and
# 1.2 m/s east: 126 stereo pairs at 1 Hz, 1.5 m between consecutive epochs, boards from 160 m down
# to about 48 m. tags.csv lists every tag's corners. Target boat at 18-140 m.
name: s1-apriltags
description: ferry moving sideways while heading towards AprilTag boards, sea and sky top and bottom, 126 pairs
kind: sea
rig: rig.yaml
rig_perturbation: {right_yaw_deg: 0.05, right_focal_scale: 1.003}
timing: {start_unix_s: 1700007200, frame_rate_hz: 1.0, frames: 126, nav_rate_hz: 50, target_rate_hz: 10}
image: {supersample: 2, blur_sigma_px: 0.5, read_noise_dn: 1.5, exposure: 1.0}
ownship:
  waypoints:
    - {t_s: 0, ned_m: [0.0, 0.0, 0], yaw_deg: 0}
    - {t_s: 62.5, ned_m: [56.2, 75.0, 0], yaw_deg: 0.5}
    - {t_s: 125, ned_m: [112.5, 150.0, 0], yaw_deg: -0.5}
  roll_amp_deg: 0.8
  roll_period_s: 6.5
  pitch_amp_deg: 0.4
  pitch_period_s: 4.7
  heave_amp_m: 0.05
  yaw_amp_deg: 0.3
sea: {albedo: 0.16, wave_contrast: 0.07, wave_length_m: 3.0, wave_speed_mps: 1.2, glint_rate: 1.0}
sky: {horizon: 0.9, zenith: 0.6, cloud_contrast: 0.06, wind_mps: [4, 1.5]}
boxes:
  - {center_ned_m: [180, 75, 0.3], size_m: [40, 420, 3.0], texture: concrete, texel_m: 0.04, seed: 400}
  - {center_ned_m: [205.7, -136.8, -6.16], size_m: [14.8, 26.3, 9.9], yaw_deg: 0.1, texture: facade, texel_m: 0.04, seed: 410}
  - {center_ned_m: [200.2, -110.2, -5.99], size_m: [16.8, 19.6, 9.6], yaw_deg: -4.1, texture: facade, texel_m: 0.04, seed: 411}
  - {center_ned_m: [199.4, -89.5, -7.03], size_m: [12.3, 17.3, 11.7], yaw_deg: 4.8, texture: facade, texel_m: 0.04, seed: 412}
  - {center_ned_m: [187.5, -59.4, -6.35], size_m: [12.1, 31.3, 10.3], yaw_deg: 0.3, texture: facade, texel_m: 0.04, seed: 413}
  - {center_ned_m: [186.1, -33.0, -5.05], size_m: [14.8, 19.8, 7.7], yaw_deg: -0.6, texture: facade, texel_m: 0.04, seed: 414}
  - {center_ned_m: [197.0, -4.0, -6.44], size_m: [16.0, 28.0, 10.5], yaw_deg: -0.4, texture: facade, texel_m: 0.04, seed: 415}
  - {center_ned_m: [204.6, 31.9, -7.68], size_m: [16.2, 39.9, 13.0], yaw_deg: -1.8, texture: facade, texel_m: 0.04, seed: 416}
  - {center_ned_m: [202.1, 64.8, -4.45], size_m: [14.4, 22.2, 6.5], yaw_deg: 3.5, texture: facade, texel_m: 0.04, seed: 417}
  - {center_ned_m: [184.6, 98.0, -7.17], size_m: [13.3, 39.0, 11.9], yaw_deg: 4.1, texture: facade, texel_m: 0.04, seed: 418}
  - {center_ned_m: [187.5, 140.3, -5.59], size_m: [15.8, 39.5, 8.8], yaw_deg: 2.8, texture: facade, texel_m: 0.04, seed: 419}
  - {center_ned_m: [207.5, 170.6, -5.36], size_m: [16.5, 17.2, 8.3], yaw_deg: -3.8, texture: facade, texel_m: 0.04, seed: 420}
  - {center_ned_m: [202.1, 189.9, -4.41], size_m: [13.1, 17.5, 6.4], yaw_deg: 0.6, texture: facade, texel_m: 0.04, seed: 421}
  - {center_ned_m: [188.8, 211.5, -6.76], size_m: [15.9, 19.8, 11.1], yaw_deg: -3.8, texture: facade, texel_m: 0.04, seed: 422}
  - {center_ned_m: [207.8, 234.3, -5.14], size_m: [16.8, 20.3, 7.9], yaw_deg: -2.0, texture: facade, texel_m: 0.04, seed: 423}
  - {center_ned_m: [204.7, 260.0, -5.58], size_m: [15.9, 20.3, 8.8], yaw_deg: -4.0, texture: facade, texel_m: 0.04, seed: 424}
  - {center_ned_m: [202.0, 286.2, -5.10], size_m: [14.0, 20.3, 7.8], yaw_deg: -2.0, texture: facade, texel_m: 0.04, seed: 425}
  - {center_ned_m: [191.2, 305.9, -6.24], size_m: [15.6, 17.3, 10.1], yaw_deg: -1.3, texture: facade, texel_m: 0.04, seed: 426}
  - {center_ned_m: [199.2, 337.0, -5.89], size_m: [17.2, 39.0, 9.4], yaw_deg: -3.2, texture: facade, texel_m: 0.04, seed: 427}
tag_boards:
  - {center_ned_m: [159.9, -20, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 0}
  - {center_ned_m: [159.9, 25, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 4}
  - {center_ned_m: [159.9, 70, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 8}
  - {center_ned_m: [159.9, 115, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 12}
  - {center_ned_m: [159.9, 160, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 16}
  - {center_ned_m: [159.9, 205, -3.5], facing_deg: 180, tags: [2, 2], tag_size_m: 1.2, gap_m: 0.3, first_id: 20}
targets:
  - name: target0
    size_m: [5.0, 2.0, 1.5]
    antenna_m: [0.5, 0.0, -2.2]
    trajectory:
      waypoints:
        - {t_s: 0, ned_m: [140.0, 10.0, -0.25]}
        - {t_s: 30, ned_m: [107.0, 21.0, -0.25]}
        - {t_s: 60, ned_m: [84.0, 77.0, -0.25]}
        - {t_s: 90, ned_m: [99.0, 105.0, -0.25]}
        - {t_s: 125, ned_m: [147.5, 162.0, -0.25]}
      roll_amp_deg: 2.0
      roll_period_s: 4.0
      pitch_amp_deg: 1.0
      pitch_period_s: 3.3
