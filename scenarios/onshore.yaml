# Onshore reference calibration session: the rig on a static mount (on a roof, 12 m above the
# yard), the thesis's 3.0 x 1.5 m checkerboard (20 x 10 squares of 0.15 m, 19 x 9 inner corners)
# moved through 40 poses at 4-25 m, tilted up to 45 degrees, covering the whole imager including
# its corners, always fully inside both images.
name: onshore
description: reference checkerboard session, 40 stereo pairs
kind: onshore
rig: rig.yaml
timing: {start_unix_s: 1700000000, frame_rate_hz: 0.5}
image: {supersample: 3, blur_sigma_px: 0.6, read_noise_dn: 1.5, exposure: 1.0}
sky: {horizon: 0.88, zenith: 0.62, cloud_contrast: 0.05}
ground: {enabled: true, down_m: 12.0, texel_m: 0.03}
boxes:
  - {center_ned_m: [90, 0, 1.0], size_m: [12, 160, 22], texture: facade, seed: 101}
  - {center_ned_m: [70, -70, 3.0], size_m: [10, 40, 18], texture: facade, seed: 102}
  - {center_ned_m: [60, 55, 6.0], size_m: [8, 30, 12], texture: foliage, seed: 103}
  - {center_ned_m: [45, -30, 9.0], size_m: [3, 20, 6], texture: container, seed: 104}
onshore:
  poses: 40
  distance_m: [4, 25]
  max_tilt_deg: 45
  max_roll_deg: 10
  margin_px: 12
  board: {type: chessboard, squares: [20, 10], square_m: 0.15, border_m: 0.15}
