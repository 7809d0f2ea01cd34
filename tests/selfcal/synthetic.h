// Synthetic SRE data for the unit tests: a true rig (core CameraModel / StereoRig), a ferry moving
// sideways along a facade with small attitude oscillations, random landmarks 20-100 m away
// (drawn as a pixel in the common image plus a range, then projected into the other two images
// with the true model), pixel noise and navigation errors. Everything is computed independently
// of the code under test: projection with core's CameraModel::Project, poses with Rigid3.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "core/camera_model.h"
#include "core/rigid3.h"
#include "selfcal/rig_state.h"
#include "selfcal/sre_solver.h"

namespace stereocal::selfcal::test {

struct SyntheticOptions {
  int epochs = 30;
  int gap = 4;                      // temporal gap, epochs (1.5 m per epoch -> 6 m)
  int per_epoch = 60;               // landmarks per constellation and epoch
  double pixel_noise = 0.0;         // px, Gaussian
  double pixel_noise_y = -1;        // px, vertical; < 0: same as pixel_noise
  double nav_position_noise = 0.0;  // m per axis, white per epoch
  double nav_attitude_noise_deg = 0.0;
  // First-order Gauss-Markov navigation position error per axis (epochs 1 s apart), on top of the
  // white part: e[k+1] = a e[k] + sqrt(1 - a^2) sigma w, a = exp(-1 s / tau).
  double nav_gm_position_sigma = 0.0;
  double nav_gm_tau_s = 60.0;
  unsigned nav_seed = 0;   // > 0: the navigation error's own generator (landmarks stay the same)
  double nav_scale = 1.0;  // measured positions = true positions x this (a scale error)
  double outlier_fraction = 0.0;  // triplets whose one observation is replaced by a random pixel
  // The right camera exposes this much later than the left (the rig has moved on by then); the
  // epochs' EpochPose carries the motion (velocity, angular velocity) either way.
  double right_delay_s = 0.0;
  // The right image's vertical saddle c (the simulator's ImageSpec::right_vertical_saddle): right
  // pixel (u, v) shows the ray the model gives at (u, v - c fy x y), x, y its normalised
  // coordinates; written here from that definition, not from selfcal's RightModelPixel.
  double right_vertical_saddle = 0.0;
  unsigned seed = 1;
};

inline StereoRig TrueRig() {
  StereoRig rig;
  rig.left = CameraModel(LensModel::kOpenCV5, {1238, 1236, 612, 538, -0.40, 0.22, 0, 0, -0.10},
                         1224, 1024);
  rig.right = CameraModel(LensModel::kOpenCV5, {1241, 1240, 619, 531, -0.39, 0.24, 0, 0, -0.12},
                          1224, 1024);
  // Right camera 1.8 m to the right, toed in by 2 deg, small pitch/roll misalignment.
  RigState s;
  s.lens = LensModel::kOpenCV5;
  s.width = 1224;
  s.height = 1024;
  s.left = rig.left.intrinsics;
  s.right = rig.right.intrinsics;
  s.rotation[kRoll] = 0.08 / kRadToDeg;
  s.rotation[kPitch] = -0.05 / kRadToDeg;
  s.rotation[kYaw] = -2.0 / kRadToDeg;
  s.baseline_length = 1.8;
  s.baseline_sign = 1;
  s.baseline_dir[kTy] = 0.012;
  s.baseline_dir[kTz] = -0.03;
  return s.ToRig();
}

// The rig as an onshore reference that is slightly off (what the sea rig drifted from).
inline StereoRig PerturbedRig(const StereoRig& truth) {
  RigState s = RigState::FromRig(truth);
  s.left[0] *= 1.003;
  s.left[1] *= 1.003;
  s.right[0] *= 0.997;
  s.right[1] *= 1.002;
  // Principal points unchanged (as the simulator's rig perturbation): a principal-point
  // difference is, to first order, indistinguishable from relative yaw/pitch (see rig_state.h).
  s.left[4] += 0.001;
  s.right[5] -= 0.003;
  s.rotation[kYaw] += 0.05 / kRadToDeg;
  s.rotation[kPitch] -= 0.03 / kRadToDeg;
  s.rotation[kRoll] += 0.03 / kRadToDeg;
  s.baseline_dir[kTy] += 0.005;
  s.baseline_dir[kTz] -= 0.01;
  return s.ToRig();
}

struct Synthetic {
  SreData data;                            // measured (noisy) observations and nav
  std::vector<Rigid3> true_nav_from_left;  // per epoch
  std::vector<bool> outlier;               // per triplet
};

inline Rigid3 BodyFromCam0() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, 1, 0);  // camera x -> starboard
  R.col(1) = Eigen::Vector3d(0, 0, 1);  // camera y -> down
  R.col(2) = Eigen::Vector3d(1, 0, 0);  // camera z -> bow
  return Rigid3(R, Eigen::Vector3d(2.0, -0.9, -3.0));
}

inline Synthetic MakeSynthetic(const StereoRig& rig, const SyntheticOptions& o) {
  std::mt19937 rng(o.seed);
  std::mt19937 outlier_rng(o.seed + 1000003u);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uni(0, 1);
  Synthetic syn;
  const Rigid3 body_from_cam0 = BodyFromCam0();
  const Rigid3 left_from_right = rig.right_from_left.Inverse();
  std::vector<EpochPose> measured;
  std::mt19937 nav_rng(o.nav_seed > 0 ? o.nav_seed : o.seed + 7919u);
  Eigen::Vector3d gm = Eigen::Vector3d::Zero();
  const double gm_a = std::exp(-1.0 / o.nav_gm_tau_s);
  // Heading north, moving east (sideways) 1.5 m per epoch (1 s), small oscillations in attitude.
  auto body_at = [](double t) {
    return Rigid3::FromRollPitchYaw(
        0.02 * std::sin(0.7 * t), 0.035 * std::sin(0.45 * t + 1), 0.03 * std::sin(0.3 * t),
        Eigen::Vector3d(0.1 * std::sin(0.2 * t), 1.5 * t, 0.05 * std::sin(t)));
  };
  std::vector<Rigid3> true_nav_from_right;
  for (int k = 0; k < o.epochs; ++k) {
    for (int i = 0; i < 3; ++i)
      gm[i] = k == 0 ? o.nav_gm_position_sigma * gauss(nav_rng)
                     : gm_a * gm[i] +
                           std::sqrt(1 - gm_a * gm_a) * o.nav_gm_position_sigma * gauss(nav_rng);
    const double t = k;
    const double roll = 0.02 * std::sin(0.7 * t), pitch = 0.035 * std::sin(0.45 * t + 1),
                 yaw = 0.03 * std::sin(0.3 * t);
    const Rigid3 nav_from_body = body_at(t);
    const Rigid3 nav_from_left = nav_from_body * body_from_cam0;
    syn.true_nav_from_left.push_back(nav_from_left);
    true_nav_from_right.push_back(body_at(t + o.right_delay_s) * body_from_cam0 * left_from_right);
    const Rigid3 meas_nav_from_body = Rigid3::FromRollPitchYaw(
        roll + o.nav_attitude_noise_deg / kRadToDeg * gauss(rng),
        pitch + o.nav_attitude_noise_deg / kRadToDeg * gauss(rng),
        yaw + o.nav_attitude_noise_deg / kRadToDeg * gauss(rng),
        o.nav_scale * nav_from_body.translation + gm +
            o.nav_position_noise * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)));
    const Rigid3 m = meas_nav_from_body * body_from_cam0;
    EpochPose p;
    p.nav_from_left_rot = m.RotationMatrix();
    p.left_in_nav = m.translation;
    // The true motion by central differences (what the navigation's own differences give).
    constexpr double h = 1e-4;
    const Rigid3 a = body_at(t - h) * body_from_cam0, b = body_at(t + h) * body_from_cam0;
    p.velocity = (b.translation - a.translation) / (2 * h);
    const Eigen::AngleAxisd turn(b.RotationMatrix() * a.RotationMatrix().transpose());
    p.angular_velocity = turn.axis() * (turn.angle() / (2 * h));
    measured.push_back(p);
  }
  auto cam_pose = [&](int epoch, int camera) {  // nav_from_cam
    return camera == 0 ? syn.true_nav_from_left[epoch] : true_nav_from_right[epoch];
  };
  // The saddle in closed form: v - c (u - cx) / fx (v - cy) = v_model, solved for v (u is kept).
  const double saddle = o.right_vertical_saddle;
  const double rfx = rig.right.intrinsics[0], rcx = rig.right.intrinsics[2];
  const double rfy = rig.right.intrinsics[1], rcy = rig.right.intrinsics[3];
  auto warp_right = [&](Eigen::Vector2d* q) {
    const double x = (q->x() - rcx) / rfx;
    q->y() = (q->y() - saddle * x * rcy) / (1 - saddle * x);
  };
  auto model_pixel_right = [&](const Eigen::Vector2d& q) {
    const double x = (q.x() - rcx) / rfx, y = (q.y() - rcy) / rfy;
    return Eigen::Vector2d(q.x(), q.y() - saddle * rfy * x * y);
  };
  auto project = [&](int epoch, int camera, const Eigen::Vector3d& X, Eigen::Vector2d* q) {
    const Rigid3 cam_from_nav = cam_pose(epoch, camera).Inverse();
    const CameraModel& cm = camera == 0 ? rig.left : rig.right;
    if (!cm.Project(cam_from_nav * X, q)) return false;
    if (camera == 1) warp_right(q);
    return q->x() > 5 && q->y() > 5 && q->x() < cm.width - 6 && q->y() < cm.height - 6;
  };
  for (int k = o.gap; k < o.epochs; ++k) {
    for (int c = 0; c < 2; ++c) {
      const Constellation con = c == 0 ? Constellation::kSre1 : Constellation::kSre2;
      // SRE1: (R_k, L_k, L_k-g), common L_k. SRE2: (L_k-g, R_k-g, R_k), common R_k-g.
      const int ea = c == 0 ? k : k - o.gap, eb = ea, ec = c == 0 ? k - o.gap : k;
      const int ca = c == 0 ? 1 : 0, cb = c == 0 ? 0 : 1, cc = cb == 0 ? 0 : 1;
      const CameraModel& common = cb == 0 ? rig.left : rig.right;
      int made = 0;
      for (int tries = 0; made < o.per_epoch && tries < 50 * o.per_epoch; ++tries) {
        const Eigen::Vector2d qb(uni(rng) * (common.width - 20) + 10,
                                 uni(rng) * (common.height - 20) + 10);
        Eigen::Vector3d ray;
        if (!common.Unproject(cb == 0 ? qb : model_pixel_right(qb), &ray)) continue;
        const double range = 20 + 80 * uni(rng);
        const Eigen::Vector3d X = cam_pose(eb, cb) * (ray.normalized() * range);
        Eigen::Vector2d qa, qc;
        if (!project(ea, ca, X, &qa) || !project(ec, cc, X, &qc)) continue;
        Triplet t;
        t.constellation = con;
        t.epoch = k;
        const int cams[3] = {ca, cb, cc}, eps[3] = {ea, eb, ec};
        Eigen::Vector2d qs[3] = {qa, qb, qc};
        for (int i = 0; i < 3; ++i) {
          qs[i] +=
              Eigen::Vector2d(o.pixel_noise * gauss(rng),
                              (o.pixel_noise_y < 0 ? o.pixel_noise : o.pixel_noise_y) * gauss(rng));
        }
        // The outliers' own draws come from a second generator, so a data set with outliers
        // has the same landmarks and noise as the one without: the tests compare the two.
        const bool out = uni(rng) < o.outlier_fraction;
        if (out) {
          const int which = static_cast<int>(uni(outlier_rng) * 3) % 3;
          qs[which] = Eigen::Vector2d(uni(outlier_rng) * 1200 + 10, uni(outlier_rng) * 1000 + 10);
        }
        for (int i = 0; i < 3; ++i) {
          t.obs[i].camera = cams[i];
          t.obs[i].epoch = eps[i];
          t.obs[i].pose = measured[eps[i]];
          t.obs[i].q = qs[i];
        }
        syn.data.triplets.push_back(t);
        syn.outlier.push_back(out);
        StereoMatch sm;
        sm.epoch = ea;
        sm.ql = ca == 0 ? qs[0] : qs[1];
        sm.qr = ca == 0 ? qs[1] : qs[0];
        syn.data.stereo_matches.push_back(sm);
        ++made;
      }
    }
  }
  syn.data.epoch_poses = measured;
  return syn;
}

}  // namespace stereocal::selfcal::test
