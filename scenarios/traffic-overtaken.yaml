# traffic-overtaken: the ferry runs north at 2 m/s and is overtaken on its starboard side by the
# target boat at about 5 m/s; the boat enters the view at about 25 m (after ~9 s) and pulls away
# to about 145 m. 100 stereo pairs at 2 Hz.
name: traffic-overtaken
description: target boat overtaking, 25 m to 145 m, 100 pairs
kind: sea
rig: rig.yaml
rig_perturbation: {right_yaw_deg: 0.05, right_focal_scale: 1.003}
timing: {start_unix_s: 1700018000, frame_rate_hz: 2.0, frames: 100, nav_rate_hz: 50, target_rate_hz: 10}
image: {supersample: 2, blur_sigma_px: 0.5, read_noise_dn: 1.5, exposure: 1.0}
ownship:
  waypoints:
    - {t_s: 0, ned_m: [0.0, 0.0, 0], yaw_deg: 0}
    - {t_s: 49.5, ned_m: [99.0, 0.0, 0], yaw_deg: 0}
  roll_amp_deg: 0.8
  roll_period_s: 6.5
  pitch_amp_deg: 0.4
  pitch_period_s: 4.7
  heave_amp_m: 0.05
  yaw_amp_deg: 0.3
sea: {albedo: 0.16, wave_contrast: 0.07, wave_length_m: 3.0, wave_speed_mps: 1.2, glint_rate: 1.0}
sky: {horizon: 0.9, zenith: 0.6, cloud_contrast: 0.06, wind_mps: [4, 1.5]}
boxes:
  - {center_ned_m: [420, 0, 0.25], size_m: [40, 700, 3.5], texture: concrete, texel_m: 0.05, seed: 499}
  - {center_ned_m: [400.9, -281.1, -18.95], size_m: [16.9, 37.7, 34.9], yaw_deg: 2.4, texture: facade, texel_m: 0.04, seed: 500}
  - {center_ned_m: [434.6, -246.7, -20.80], size_m: [21.0, 19.9, 38.6], yaw_deg: -0.8, texture: facade, texel_m: 0.04, seed: 501}
  - {center_ned_m: [402.9, -227.6, -20.98], size_m: [22.0, 16.0, 39.0], yaw_deg: -2.4, texture: facade, texel_m: 0.04, seed: 502}
  - {center_ned_m: [399.9, -199.7, -11.61], size_m: [22.2, 29.9, 20.2], yaw_deg: -4.3, texture: facade, texel_m: 0.04, seed: 503}
  - {center_ned_m: [419.6, -168.5, -19.43], size_m: [17.8, 29.0, 35.9], yaw_deg: 4.2, texture: facade, texel_m: 0.04, seed: 504}
  - {center_ned_m: [410.1, -144.7, -11.27], size_m: [15.6, 15.4, 19.5], yaw_deg: -3.2, texture: facade, texel_m: 0.04, seed: 505}
  - {center_ned_m: [410.1, -119.8, -9.34], size_m: [23.9, 29.3, 15.7], yaw_deg: 4.8, texture: facade, texel_m: 0.04, seed: 506}
  - {center_ned_m: [394.7, -84.9, -15.68], size_m: [15.4, 32.3, 28.4], yaw_deg: -4.8, texture: facade, texel_m: 0.04, seed: 507}
  - {center_ned_m: [391.7, -47.0, -20.98], size_m: [21.4, 32.5, 39.0], yaw_deg: -0.2, texture: facade, texel_m: 0.04, seed: 508}
  - {center_ned_m: [394.0, -14.7, -21.49], size_m: [20.5, 23.0, 40.0], yaw_deg: 2.4, texture: facade, texel_m: 0.04, seed: 509}
  - {center_ned_m: [431.7, 19.0, -17.35], size_m: [24.2, 33.4, 31.7], yaw_deg: -1.5, texture: facade, texel_m: 0.04, seed: 510}
  - {center_ned_m: [412.3, 58.7, -19.70], size_m: [22.9, 37.5, 36.4], yaw_deg: 3.6, texture: facade, texel_m: 0.04, seed: 511}
  - {center_ned_m: [419.7, 96.4, -12.85], size_m: [21.1, 30.6, 22.7], yaw_deg: -4.2, texture: facade, texel_m: 0.04, seed: 512}
  - {center_ned_m: [425.9, 135.7, -19.82], size_m: [18.9, 39.8, 36.6], yaw_deg: 2.4, texture: facade, texel_m: 0.04, seed: 513}
  - {center_ned_m: [395.4, 172.3, -19.24], size_m: [22.5, 26.0, 35.5], yaw_deg: -4.7, texture: facade, texel_m: 0.04, seed: 514}
  - {center_ned_m: [424.9, 202.6, -10.72], size_m: [20.0, 27.0, 18.4], yaw_deg: 1.1, texture: facade, texel_m: 0.04, seed: 515}
  - {center_ned_m: [405.9, 232.4, -7.66], size_m: [21.8, 21.4, 12.3], yaw_deg: -3.0, texture: facade, texel_m: 0.04, seed: 516}
  - {center_ned_m: [414.1, 263.3, -16.74], size_m: [23.9, 37.6, 30.5], yaw_deg: -1.7, texture: facade, texel_m: 0.04, seed: 517}
  - {center_ned_m: [432.4, 296.3, -13.53], size_m: [24.1, 20.0, 24.1], yaw_deg: 3.8, texture: facade, texel_m: 0.04, seed: 518}
targets:
  - name: target0
    size_m: [5.0, 2.0, 1.5]
    antenna_m: [0.5, 0.0, -2.2]
    trajectory:
      waypoints:
        - {t_s: 0, ned_m: [-5.0, 12.0, -0.25]}
        - {t_s: 49.5, ned_m: [242.5, 5.0, -0.25]}
      roll_amp_deg: 2.0
      roll_period_s: 4.0
      pitch_amp_deg: 1.0
      pitch_period_s: 3.3
