# The one base rig shared by every preset (docs/scenario-format.md, "rig file").
# Modelled on the thesis's milliAmpere rig: two FLIR Blackfly S at half resolution (1224 x 1024),
# 8.5 mm lenses (f about 1238 px), baseline 1.8 m, each camera toed in by 1 degree.
# Sea presets perturb it (rig_perturbation: right camera +0.05 deg yaw, +0.3 % focal length by
# default), so the onshore reference is slightly out of date at sea, as in life.
rig:
  name: sim-milliampere
  width: 1224
  height: 1024
  lens_model: LENSMODEL_OPENCV5
  # fx fy cx cy k1 k2 p1 p2 k3 (mrcal order)
  left:  {intrinsics: [1238.0, 1238.0, 615.0, 538.0, -0.400, 0.230, 0.00012, -0.00008, -0.100]}
  right: {intrinsics: [1236.5, 1236.5, 622.0, 533.0, -0.395, 0.225, -0.00010, 0.00011, -0.090]}
  baseline_m: 1.8
  relative_yaw_deg: 2.0     # toe-in: each camera turned 1 degree towards the other
  relative_pitch_deg: 0.05
  relative_roll_deg: -0.03
  # Mounting on the bow (body: x bow, y starboard, z down; origin on the waterline amidships):
  # cam0 2 m forward, 0.9 m to port, 2.5 m above the water, looking ahead, pitched down 1 degree.
  # rpy_deg as session.yaml's body_from_cam0 (Rz(yaw) Ry(pitch) Rx(roll)); [90, 0, 90] is level.
  body_from_cam0: {t_m: [2.0, -0.9, -2.5], rpy_deg: [89.0, 0.0, 90.0]}
