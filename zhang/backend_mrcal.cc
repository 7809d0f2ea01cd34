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
#include <cmath>
#include <numeric>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "core/timer.h"
#include "zhang/problem.h"

extern "C" {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#include <mrcal/mrcal.h>
#pragma GCC diagnostic pop
}

namespace stereocal::zhang {
namespace {

// The registry names every model by mrcal's name, so mrcal's own lookup gives its type.
mrcal_lensmodel_type_t MrcalType(LensModel lens) {
  const mrcal_lensmodel_type_t type = VisitLensModel(
      lens, [](auto model) { return mrcal_lensmodel_type_from_name(decltype(model)::kName); });
  if (!mrcal_lensmodel_type_is_valid(type))
    throw InputError("mrcal backend: mrcal does not know the lens model " + LensModelName(lens));
  return type;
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

// The problem in mrcal's arrays: observations ordered by frame, their corners in one pool
// (weight -1 for a point not seen or an outlier), and the state mrcal_optimize refines in place.
struct MrcalProblem {
  int ncam = 1, nframes = 0, nobs = 0, W = 0, H = 0, nparams = 0;
  std::vector<int> order;  // mrcal observation k is problem->observations[order[k]]
  std::vector<mrcal_observation_board_t> obs_board;
  std::vector<mrcal_point3_t> pool;  // nobs * W * H
  std::vector<double> intrinsics;    // ncam * nparams
  std::vector<int> imagersizes;
  std::vector<mrcal_pose_t> extrinsics;  // ncam - 1
  std::vector<mrcal_pose_t> frames;
  mrcal_calobject_warp_t warp;
  mrcal_lensmodel_t lensmodel;
  mrcal_problem_constants_t constants;
  double spacing = 0;

  mrcal_point3_t& Point(int k, int grid_index) {
    return pool[static_cast<size_t>(k) * W * H + grid_index];
  }
  const mrcal_point3_t& Point(int k, int grid_index) const {
    return pool[static_cast<size_t>(k) * W * H + grid_index];
  }
};

void CheckMrcalCanSolve(const BoardSpec& board, const BackendOptions& options) {
  if (!board.IsRegularGrid())
    throw InputError("board " + board.ToString() +
                     ": mrcal models a board as a regular grid; this AprilTag grid is not one "
                     "(tag spacing != 1): use --backend opencv");
  if (options.radial_only)
    throw InputError(
        "--radial-only: mrcal cannot hold single distortion parameters; use "
        "--backend opencv");
}

void FillMrcalObservations(const Problem& problem, MrcalProblem* m) {
  const BoardSpec& board = problem.board;
  // mrcal expects board observations ordered by frame.
  m->order.resize(problem.observations.size());
  std::iota(m->order.begin(), m->order.end(), 0);
  std::stable_sort(m->order.begin(), m->order.end(), [&](int a, int b) {
    const Observation &oa = problem.observations[a], &ob = problem.observations[b];
    return oa.frame != ob.frame ? oa.frame < ob.frame : oa.camera < ob.camera;
  });
  m->nobs = static_cast<int>(m->order.size());
  m->obs_board.resize(m->nobs);
  m->pool.resize(static_cast<size_t>(m->nobs) * m->W * m->H);
  for (auto& p : m->pool) p.x = p.y = p.z = -1.0;
  for (int k = 0; k < m->nobs; ++k) {
    const Observation& o = problem.observations[m->order[k]];
    m->obs_board[k].icam.intrinsics = o.camera;
    m->obs_board[k].icam.extrinsics = o.camera - 1;
    m->obs_board[k].iframe = o.frame;
    for (size_t i = 0; i < o.ids.size(); ++i) {
      mrcal_point3_t& p = m->Point(k, board.GridIndex(o.ids[i]));
      p.x = o.pixels[i].x();
      p.y = o.pixels[i].y();
      p.z = o.outlier[i] ? -1.0 : 1.0;  // level 0 -> weight 1 (as mrcal reads corners.vnl)
    }
  }
}

void FillMrcalState(const Problem& problem, const Solution& seed, const BackendOptions& options,
                    MrcalProblem* m) {
  m->intrinsics.assign(static_cast<size_t>(m->ncam) * m->nparams, 0.0);
  m->imagersizes.resize(2 * m->ncam);
  for (int c = 0; c < m->ncam; ++c) {
    const std::vector<double>& s = seed.camera[c].intrinsics;
    for (int i = 0; i < m->nparams && i < static_cast<int>(s.size()); ++i)
      m->intrinsics[c * m->nparams + i] = s[i];
    m->imagersizes[2 * c] = problem.width[c];
    m->imagersizes[2 * c + 1] = problem.height[c];
  }
  m->extrinsics.resize(std::max(0, m->ncam - 1));
  if (m->ncam > 1) m->extrinsics[0] = ToPose(seed.right_from_left);
  m->frames.resize(m->nframes);
  for (int f = 0; f < m->nframes; ++f) m->frames[f] = ToPose(seed.ref_from_board[f]);
  m->warp.x2 = seed.board_warp[0];
  m->warp.y2 = seed.board_warp[1];
  m->lensmodel.type = MrcalType(options.lens);
  m->constants.point_min_range = -1.0;  // no discrete points in this problem
  m->constants.point_max_range = -1.0;
}

MrcalProblem ToMrcal(const Problem& problem, const Solution& seed, const BackendOptions& options) {
  MrcalProblem m;
  m.ncam = problem.num_cameras;
  m.nframes = static_cast<int>(problem.frame_t_ns.size());
  m.W = problem.board.GridWidth();
  m.H = problem.board.GridHeight();
  m.nparams = NumIntrinsics(options.lens);
  m.spacing = problem.board.GridSpacing();
  FillMrcalObservations(problem, &m);
  FillMrcalState(problem, seed, options, &m);
  return m;
}

// What a stage frees: the intrinsics core, the distortion, mrcal's regularisation and outlier
// rejection, the board warp (frames and extrinsics are always free).
struct MrcalStage {
  std::string name;
  bool core = false, distortion = false, regularize = false, outliers = false, warp = false;
};

mrcal_problem_selections_t Selections(const MrcalStage& stage, const BackendOptions& options) {
  mrcal_problem_selections_t sel;
  sel.do_optimize_intrinsics_core = stage.core;
  // mrcal's first four intrinsics are the core (fx fy cx cy); the rest is the distortion.
  sel.do_optimize_intrinsics_distortions = stage.distortion && NumIntrinsics(options.lens) > 4;
  // True also for one camera (no extrinsics: nothing to free), as mrcal-calibrate-cameras sets
  // it; mrcal.projection_uncertainty() refuses a problem with it false.
  sel.do_optimize_extrinsics = true;
  sel.do_optimize_frames = true;
  sel.do_optimize_calobject_warp = stage.warp;
  sel.do_apply_regularization = stage.regularize;
  sel.do_apply_outlier_rejection = stage.outliers;
  return sel;
}

std::vector<double> PoseValues(const std::vector<mrcal_pose_t>& poses) {
  std::vector<double> v;
  for (const mrcal_pose_t& p : poses) v.insert(v.end(), {p.r.x, p.r.y, p.r.z, p.t.x, p.t.y, p.t.z});
  return v;
}

// The observations in mrcal.optimize()'s arrays: observations_board (Nobs, H, W, 3: x, y,
// weight; weight < 0 an outlier or a point not seen), indices_frame_camintrinsics_camextrinsics
// (Nobs, 3) and the image paths in the same order.
void AddObservationInputs(const MrcalProblem& m, const Problem& problem,
                          MrcalOptimizationInputs* oi) {
  std::vector<double> board;
  board.reserve(m.pool.size() * 3);
  for (const mrcal_point3_t& p : m.pool) board.insert(board.end(), {p.x, p.y, p.z});
  std::vector<int32_t> indices;
  std::vector<std::string> paths;
  for (int k = 0; k < m.nobs; ++k) {
    const mrcal_observation_board_t& o = m.obs_board[k];
    indices.insert(indices.end(), {o.iframe, o.icam.intrinsics, o.icam.extrinsics});
    paths.push_back(problem.observations[m.order[k]].path);
  }
  const auto nobs = static_cast<size_t>(m.nobs);
  oi->emplace_back("observations_board", NpyValue::Float64(board, {nobs, static_cast<size_t>(m.H),
                                                                   static_cast<size_t>(m.W), 3}));
  oi->emplace_back("indices_frame_camintrinsics_camextrinsics",
                   NpyValue::Int32(indices, {nobs, 3}));
  oi->emplace_back("imagepaths", NpyValue::Strings(paths));
}

// The keyword arguments of mrcal.optimize() for the problem `m` holds after the stage `sel`
// solved it, as mrcal-calibrate-cameras stores them: re-running mrcal.optimize(**inputs) is that
// stage again, from its optimum.
MrcalOptimizationInputs OptimizationInputs(const MrcalProblem& m, const Problem& problem,
                                           const mrcal_problem_selections_t& sel,
                                           const BackendOptions& options) {
  const auto ncam = static_cast<size_t>(m.ncam);
  MrcalOptimizationInputs oi;
  oi.emplace_back("intrinsics",
                  NpyValue::Float64(m.intrinsics, {ncam, static_cast<size_t>(m.nparams)}));
  oi.emplace_back("extrinsics_rt_fromref",
                  NpyValue::Float64(PoseValues(m.extrinsics), {ncam - 1, 6}));
  oi.emplace_back("frames_rt_toref",
                  NpyValue::Float64(PoseValues(m.frames), {static_cast<size_t>(m.nframes), 6}));
  oi.emplace_back("points", NpyValue::None());
  AddObservationInputs(m, problem, &oi);
  oi.emplace_back("observations_point", NpyValue::None());
  oi.emplace_back("indices_point_camintrinsics_camextrinsics", NpyValue::None());
  oi.emplace_back("lensmodel", NpyValue::String(LensModelName(options.lens)));
  oi.emplace_back(
      "imagersizes",
      NpyValue::Int32(std::vector<int32_t>(m.imagersizes.begin(), m.imagersizes.end()), {ncam, 2}));
  oi.emplace_back("calobject_warp", NpyValue::Float64({m.warp.x2, m.warp.y2}, {2}));
  oi.emplace_back("do_optimize_intrinsics_core", NpyValue::Bool(sel.do_optimize_intrinsics_core));
  oi.emplace_back("do_optimize_intrinsics_distortions",
                  NpyValue::Bool(sel.do_optimize_intrinsics_distortions));
  oi.emplace_back("do_optimize_extrinsics", NpyValue::Bool(sel.do_optimize_extrinsics));
  oi.emplace_back("do_optimize_frames", NpyValue::Bool(sel.do_optimize_frames));
  oi.emplace_back("do_optimize_calobject_warp", NpyValue::Bool(sel.do_optimize_calobject_warp));
  oi.emplace_back("calibration_object_spacing", NpyValue::Scalar(m.spacing));
  oi.emplace_back("do_apply_outlier_rejection", NpyValue::Bool(sel.do_apply_outlier_rejection));
  oi.emplace_back("do_apply_regularization", NpyValue::Bool(sel.do_apply_regularization));
  oi.emplace_back("verbose", NpyValue::Bool(false));
  return oi;
}

// One mrcal_optimize call, refining `m` in place; its figures go into `sol` and `stages`.
void RunMrcalStage(const MrcalStage& stage, const BackendOptions& options, MrcalProblem* m,
                   Solution* sol, nlohmann::json* stages) {
  const mrcal_problem_selections_t sel = Selections(stage, options);
  const int nmeas = mrcal_num_measurements(m->nobs, 0, m->W, m->H, m->ncam, m->ncam - 1, m->nframes,
                                           0, 0, sel, &m->lensmodel);
  std::vector<double> x(nmeas);
  const Stopwatch watch;
  const mrcal_stats_t stats = mrcal_optimize(
      nullptr, 0, x.data(), nmeas * static_cast<int>(sizeof(double)), m->intrinsics.data(),
      m->extrinsics.data(), m->frames.data(), nullptr, &m->warp, m->ncam, m->ncam - 1, m->nframes,
      0, 0, m->obs_board.data(), nullptr, m->nobs, 0, m->pool.data(), &m->lensmodel,
      m->imagersizes.data(), sel, &m->constants, m->spacing, m->W, m->H, options.verbose, false);
  const double seconds = watch.Seconds();
  sol->stage_seconds["solve." + stage.name] = seconds;
  sol->stage_order.push_back("solve." + stage.name);
  stages->push_back({{"stage", stage.name},
                     {"rms_px", stats.rms_reproj_error__pixels},
                     {"outliers", stats.Noutliers},
                     {"seconds", seconds}});
  if (!std::isfinite(stats.rms_reproj_error__pixels) || stats.rms_reproj_error__pixels < 0)
    throw RuntimeFailure("mrcal_optimize failed in stage '" + stage.name + "' (RMS " +
                         std::to_string(stats.rms_reproj_error__pixels) + ")");
  sol->backend_rms_px = stats.rms_reproj_error__pixels;
  sol->backend_info["outliers"] = stats.Noutliers;
}

// The refined state back into `sol`, and the outliers mrcal found (weight < 0 on output) into
// the problem's observations.
void ReadBackMrcal(const MrcalProblem& m, const BackendOptions& options, Problem* problem,
                   Solution* sol) {
  for (int c = 0; c < m.ncam; ++c) {
    sol->camera[c] = CameraModel(options.lens,
                                 std::vector<double>(m.intrinsics.begin() + c * m.nparams,
                                                     m.intrinsics.begin() + (c + 1) * m.nparams),
                                 problem->width[c], problem->height[c]);
  }
  if (m.ncam > 1) sol->right_from_left = FromPose(m.extrinsics[0]);
  for (int f = 0; f < m.nframes; ++f) sol->ref_from_board[f] = FromPose(m.frames[f]);
  sol->board_warp[0] = options.optimize_board_warp ? m.warp.x2 : 0.0;
  sol->board_warp[1] = options.optimize_board_warp ? m.warp.y2 : 0.0;
  sol->board_warp_solved = options.optimize_board_warp;
  for (int k = 0; k < m.nobs; ++k) {
    Observation& o = problem->observations[m.order[k]];
    for (size_t i = 0; i < o.ids.size(); ++i)
      o.outlier[i] = m.Point(k, problem->board.GridIndex(o.ids[i])).z < 0;
  }
}

}  // namespace

Solution SolveMrcal(Problem* problem, const Solution& seed, const BackendOptions& options) {
  CheckMrcalCanSolve(problem->board, options);
  MrcalProblem m = ToMrcal(*problem, seed, options);
  Solution sol = seed;
  nlohmann::json stages = nlohmann::json::array();
  RunMrcalStage({"geometry"}, options, &m, &sol, &stages);
  RunMrcalStage({"core", true}, options, &m, &sol, &stages);
  const MrcalStage last =
      options.optimize_board_warp
          ? MrcalStage{"board_warp", true, true, true, options.outlier_rejection, true}
          : MrcalStage{"distortion", true, true, true, options.outlier_rejection};
  if (options.optimize_board_warp)
    RunMrcalStage({"distortion", true, true, true, options.outlier_rejection}, options, &m, &sol,
                  &stages);
  RunMrcalStage(last, options, &m, &sol, &stages);
  sol.backend_info["stages"] = stages;
  sol.backend_info["library"] = "libmrcal mrcal_optimize";
  ReadBackMrcal(m, options, problem, &sol);
  sol.mrcal_optimization_inputs = SerializeMrcalOptimizationInputs(
      OptimizationInputs(m, *problem, Selections(last, options), options));
  return sol;
}

}  // namespace stereocal::zhang
