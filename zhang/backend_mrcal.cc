// mrcal refinement through libmrcal's C API (mrcal_optimize). This is the only translation unit
// that includes mrcal.h (no extern "C" of its own; its anonymous structs are C11, hence the
// pragma).
//
// Staged like mrcal-calibrate-cameras (/usr/bin/mrcal-calibrate-cameras, solve_initial()), but
// seeded with Zhang's closed form (zhang_init.h) instead of mrcal's stereographic seed:
//   1. geometry: frames + extrinsics, intrinsics held at the seed
//   2. core: + fx fy cx cy
//   3. distortion: + all distortion parameters, mrcal's regularisation and outlier rejection
//   4. board warp: + calobject_warp (mrcal's final full solve), when enabled
#include <chrono>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "zhang/problem.h"

extern "C" {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#include <mrcal/mrcal.h>
#pragma GCC diagnostic pop
}

namespace stereocal::zhang {
namespace {

mrcal_lensmodel_type_t MrcalType(LensModel lens) {
  switch (lens) {
    case LensModel::kPinhole:
      return MRCAL_LENSMODEL_PINHOLE;
    case LensModel::kOpenCV4:
      return MRCAL_LENSMODEL_OPENCV4;
    case LensModel::kOpenCV5:
      return MRCAL_LENSMODEL_OPENCV5;
    case LensModel::kOpenCV8:
      return MRCAL_LENSMODEL_OPENCV8;
  }
  return MRCAL_LENSMODEL_INVALID;
}

mrcal_pose_t ToPose(const Rigid3& T) {
  double rt[6];
  T.ToRt(rt);
  mrcal_pose_t p;
  p.r.x = rt[0];
  p.r.y = rt[1];
  p.r.z = rt[2];
  p.t.x = rt[3];
  p.t.y = rt[4];
  p.t.z = rt[5];
  return p;
}

Rigid3 FromPose(const mrcal_pose_t& p) {
  const double rt[6] = {p.r.x, p.r.y, p.r.z, p.t.x, p.t.y, p.t.z};
  return Rigid3::FromRt(rt);
}

}  // namespace

Solution SolveMrcal(Problem* problem, const Solution& seed, const BackendOptions& options) {
  const BoardSpec& board = problem->board;
  if (!board.IsRegularGrid())
    throw InputError("board " + board.ToString() +
                     ": mrcal models a board as a regular grid; this AprilTag grid is not one "
                     "(tag spacing != 1): use --backend opencv");
  if (options.radial_only)
    throw InputError("--radial-only: mrcal cannot hold single distortion parameters; use "
                     "--backend opencv");
  const int ncam = problem->num_cameras;
  const int nframes = static_cast<int>(problem->frame_t_ns.size());
  const int W = board.GridWidth(), H = board.GridHeight();
  const int nparams = NumIntrinsics(options.lens);

  // mrcal expects board observations ordered by frame.
  std::vector<int> order(problem->observations.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const Observation &oa = problem->observations[a], &ob = problem->observations[b];
    return oa.frame != ob.frame ? oa.frame < ob.frame : oa.camera < ob.camera;
  });
  const int nobs = static_cast<int>(order.size());
  std::vector<mrcal_observation_board_t> obs_board(nobs);
  std::vector<mrcal_point3_t> pool(static_cast<size_t>(nobs) * W * H);
  for (auto& p : pool) p.x = p.y = p.z = -1.0;
  for (int k = 0; k < nobs; ++k) {
    const Observation& o = problem->observations[order[k]];
    obs_board[k].icam.intrinsics = o.camera;
    obs_board[k].icam.extrinsics = o.camera - 1;
    obs_board[k].iframe = o.frame;
    for (size_t i = 0; i < o.ids.size(); ++i) {
      mrcal_point3_t& p = pool[static_cast<size_t>(k) * W * H + board.GridIndex(o.ids[i])];
      p.x = o.pixels[i].x();
      p.y = o.pixels[i].y();
      p.z = o.outlier[i] ? -1.0 : 1.0;  // level 0 -> weight 1 (as mrcal reads corners.vnl)
    }
  }

  std::vector<double> intrinsics(static_cast<size_t>(ncam) * nparams, 0.0);
  std::vector<int> imagersizes(2 * ncam);
  for (int c = 0; c < ncam; ++c) {
    const std::vector<double>& s = seed.camera[c].intrinsics;
    for (int i = 0; i < nparams && i < static_cast<int>(s.size()); ++i)
      intrinsics[c * nparams + i] = s[i];
    imagersizes[2 * c] = problem->width[c];
    imagersizes[2 * c + 1] = problem->height[c];
  }
  std::vector<mrcal_pose_t> extrinsics(std::max(0, ncam - 1));
  if (ncam > 1) extrinsics[0] = ToPose(seed.right_from_left);
  std::vector<mrcal_pose_t> frames(nframes);
  for (int f = 0; f < nframes; ++f) frames[f] = ToPose(seed.ref_from_board[f]);
  mrcal_calobject_warp_t warp;
  warp.x2 = seed.board_warp[0];
  warp.y2 = seed.board_warp[1];

  mrcal_lensmodel_t lensmodel;
  lensmodel.type = MrcalType(options.lens);
  mrcal_problem_constants_t constants;
  constants.point_min_range = -1.0;  // no discrete points in this problem
  constants.point_max_range = -1.0;

  Solution sol = seed;
  nlohmann::json stages = nlohmann::json::array();
  auto run_stage = [&](const std::string& name, bool core, bool distortion, bool regularize,
                       bool outliers, bool do_warp) {
    mrcal_problem_selections_t sel;
    sel.do_optimize_intrinsics_core = core;
    sel.do_optimize_intrinsics_distortions = distortion && options.lens != LensModel::kPinhole;
    sel.do_optimize_extrinsics = ncam > 1;
    sel.do_optimize_frames = true;
    sel.do_optimize_calobject_warp = do_warp;
    sel.do_apply_regularization = regularize;
    sel.do_apply_outlier_rejection = outliers;
    const int nmeas = mrcal_num_measurements(nobs, 0, W, H, ncam, ncam - 1, nframes, 0, 0, sel,
                                             &lensmodel);
    std::vector<double> x(nmeas);
    const auto t0 = std::chrono::steady_clock::now();
    const mrcal_stats_t stats = mrcal_optimize(
        nullptr, 0, x.data(), nmeas * static_cast<int>(sizeof(double)), intrinsics.data(), extrinsics.data(), frames.data(), nullptr,
        &warp, ncam, ncam - 1, nframes, 0, 0, obs_board.data(), nullptr, nobs, 0, pool.data(),
        &lensmodel, imagersizes.data(), sel, &constants, board.GridSpacing(), W, H,
        options.verbose, false);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sol.stage_seconds["solve." + name] = seconds;
    sol.stage_order.push_back("solve." + name);
    stages.push_back({{"stage", name},
                      {"rms_px", stats.rms_reproj_error__pixels},
                      {"outliers", stats.Noutliers},
                      {"seconds", seconds}});
    if (!std::isfinite(stats.rms_reproj_error__pixels) || stats.rms_reproj_error__pixels < 0)
      throw RuntimeFailure("mrcal_optimize failed in stage '" + name + "' (RMS " +
                           std::to_string(stats.rms_reproj_error__pixels) + ")");
    sol.backend_rms_px = stats.rms_reproj_error__pixels;
    sol.backend_info["outliers"] = stats.Noutliers;
  };
  run_stage("geometry", false, false, false, false, false);
  run_stage("core", true, false, false, false, false);
  run_stage("distortion", true, true, true, options.outlier_rejection, false);
  if (options.optimize_board_warp) {
    run_stage("board_warp", true, true, true, options.outlier_rejection, true);
  }
  sol.backend_info["stages"] = stages;
  sol.backend_info["library"] = "libmrcal mrcal_optimize";

  for (int c = 0; c < ncam; ++c) {
    sol.camera[c] = CameraModel(
        options.lens,
        std::vector<double>(intrinsics.begin() + c * nparams,
                            intrinsics.begin() + (c + 1) * nparams),
        problem->width[c], problem->height[c]);
  }
  if (ncam > 1) sol.right_from_left = FromPose(extrinsics[0]);
  for (int f = 0; f < nframes; ++f) sol.ref_from_board[f] = FromPose(frames[f]);
  sol.board_warp[0] = options.optimize_board_warp ? warp.x2 : 0.0;
  sol.board_warp[1] = options.optimize_board_warp ? warp.y2 : 0.0;
  // Outliers mrcal found (weight < 0 on output).
  for (int k = 0; k < nobs; ++k) {
    Observation& o = problem->observations[order[k]];
    for (size_t i = 0; i < o.ids.size(); ++i) {
      const mrcal_point3_t& p = pool[static_cast<size_t>(k) * W * H + board.GridIndex(o.ids[i])];
      o.outlier[i] = p.z < 0;
    }
  }
  return sol;
}

}  // namespace stereocal::zhang
