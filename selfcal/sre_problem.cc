#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // see sre_cost.cc
#include <algorithm>
#include <cmath>

#include "selfcal/sre_internal.h"
#include "selfcal/uncertainty.h"

namespace stereocal::selfcal::sre_internal {

FreeLayout Layout(const RigState& s, const std::vector<std::string>& free_params) {
  FreeLayout l;
  for (const ParamRef& p : AllParams(s.lens)) {
    if (std::find(free_params.begin(), free_params.end(), p.name) == free_params.end()) continue;
    l.free_index[p.block].push_back(p.offset);
    l.names.push_back(p.name);
  }
  for (const std::string& n : free_params)
    if (!FindParam(s.lens, n)) throw InputError("selfcal: unknown parameter '" + n + "'");
  return l;
}

bool IsFree(const SreSolveOptions& o, const std::string& name) {
  return std::find(o.free_params.begin(), o.free_params.end(), name) != o.free_params.end();
}

// The structured focal prior applies when it is set up and all four focal lengths are free.
bool FocalStructured(const SreSolveOptions& o) {
  return o.prior.enabled && o.prior.focal.enabled && IsFree(o, "left.fx") && IsFree(o, "left.fy") &&
         IsFree(o, "right.fx") && IsFree(o, "right.fy");
}

namespace {

double EpochTime(const SreData& data, int epoch) {
  return epoch < static_cast<int>(data.epoch_time_s.size()) ? data.epoch_time_s[epoch]
                                                            : static_cast<double>(epoch);
}

// One SRE residual per selected triplet; marks the epochs whose navigation corrections they use.
void AddSreResiduals(const SreData& data, const Selection& sel, RigState* s, Corrections* corr,
                     ceres::LossFunction* loss, ceres::Problem* P, Built* b,
                     std::vector<bool>* nav_used) {
  for (const Weighted& w : sel.sre) {
    const Triplet& t = data.triplets[w.index];
    double* cab = (*corr)[t.obs[1].epoch].data();
    double* cc = (*corr)[t.obs[2].epoch].data();
    (*nav_used)[t.obs[1].epoch] = (*nav_used)[t.obs[2].epoch] = true;
    b->data_ids.push_back(P->AddResidualBlock(MakeSreCost(*s, t.obs, 1.0 / w.sigma), loss,
                                              s->BlockData(0), s->BlockData(1), s->BlockData(2),
                                              s->BlockData(3), s->BlockData(kTiming),
                                              s->BlockData(kRightWarp), cab, cc));
  }
}

// The used epochs' navigation corrections: estimated with their prior ("white" per epoch or the
// Gauss-Markov chain), or held at zero.
void AddNavPriors(const SreData& data, const std::vector<bool>& nav_used, const SreSolveOptions& o,
                  Corrections* corr, ceres::Problem* P, Built* b) {
  const double sa = o.nav_attitude_sigma_deg / kRadToDeg, sp = o.nav_position_sigma;
  const bool gm = o.nav_prior == NavPriorForm::kGaussMarkov;
  int prev = -1;
  for (size_t e = 0; e < corr->size(); ++e) {
    if (!nav_used[e]) continue;
    double* c = (*corr)[e].data();
    if (!o.estimate_nav) {
      P->SetParameterBlockConstant(c);
      continue;
    }
    b->nav_blocks.push_back(c);
    if (!gm) {
      b->nav_prior_ids.push_back(P->AddResidualBlock(
          new PriorCost(6, {0, 1, 2, 3, 4, 5}, {0, 0, 0, 0, 0, 0}, {sa, sa, sa, sp, sp, sp}),
          nullptr, c));
    } else if (prev < 0) {
      b->nav_prior_ids.push_back(P->AddResidualBlock(MakeNavStartPrior(o.nav_error), nullptr, c));
    } else {
      // Epochs without a used triplet are skipped: the step spans their time (the process is
      // Markov, so this is the exact marginal of the sampled chain).
      const double dt = EpochTime(data, static_cast<int>(e)) - EpochTime(data, prev);
      b->nav_prior_ids.push_back(
          P->AddResidualBlock(MakeNavStepPrior(o.nav_error, dt), nullptr, (*corr)[prev].data(), c));
    }
    prev = static_cast<int>(e);
  }
}

void AddCoplanarityResiduals(const SreData& data, const Selection& sel, RigState* s,
                             ceres::LossFunction* loss, ceres::Problem* P, Built* b) {
  for (const Weighted& w : sel.cop) {
    const StereoMatch& m = data.stereo_matches[w.index];
    b->data_ids.push_back(P->AddResidualBlock(
        MakeCoplanarityCost(*s, m.ql, m.qr, MotionOf(data, m.epoch), 1.0 / w.sigma), loss,
        s->BlockData(0), s->BlockData(1), s->BlockData(2), s->BlockData(3), s->BlockData(kTiming),
        s->BlockData(kRightWarp)));
    b->coplanarity_ids.push_back(b->data_ids.back());
    b->coplanarity_left_px.push_back(m.ql);
  }
}

// The parameter at (block, offset) of the lens model's state.
ParamRef ParamAt(LensModel lens, int block, int offset) {
  for (const ParamRef& p : AllParams(lens))
    if (p.block == block && p.offset == offset) return p;
  throw std::logic_error("selfcal: no parameter at block " + std::to_string(block) + " offset " +
                         std::to_string(offset));
}

// Quadratic prior on rig block k's free coordinates (no loss function: a robust loss would let
// the data overrule the prior); fx, fy are left to the structured focal prior when it applies.
void AddBlockPrior(RigState* s, int k, const std::vector<int>& free_index, const SreSolveOptions& o,
                   bool focal_structured, ceres::Problem* P, Built* b) {
  std::vector<double> mean, sigma;
  std::vector<int> index;
  for (int i : free_index) {
    const ParamRef ref = ParamAt(s->lens, k, i);
    if (focal_structured && (k == kLeftIntrinsics || k == kRightIntrinsics) && i < 2) continue;
    auto it = o.prior.sigma.find(ref.name);
    if (it == o.prior.sigma.end() || !(it->second > 0))
      throw InputError("selfcal: no prior sigma for free parameter '" + ref.name + "'");
    index.push_back(i);
    mean.push_back(GetParam(o.prior.mean, ref));
    sigma.push_back(it->second);
  }
  if (!index.empty())
    b->rig_prior_ids.push_back(P->AddResidualBlock(
        new PriorCost(s->BlockSize(k), index, mean, sigma), nullptr, s->BlockData(k)));
}

// Rig blocks: constant, partly constant (SubsetManifold) or free, with their priors.
void SetRigBlocks(RigState* s, const FreeLayout& layout, const SreSolveOptions& o,
                  ceres::Problem* P, Built* b) {
  const bool focal_structured = FocalStructured(o);
  for (int k = 0; k < kNumBlocks; ++k) {
    double* block = s->BlockData(k);
    const int size = s->BlockSize(k);
    if (!P->HasParameterBlock(block)) P->AddParameterBlock(block, size);
    const std::vector<int>& fi = layout.free_index[k];
    if (fi.empty()) {
      P->SetParameterBlockConstant(block);
      continue;
    }
    b->free_blocks.push_back(block);
    HoldConstantSubset(P, block, size, fi);
    if (o.prior.enabled) AddBlockPrior(s, k, fi, o, focal_structured, P, b);
  }
  if (focal_structured)
    b->rig_prior_ids.push_back(
        P->AddResidualBlock(MakeFocalPriorCost(o.prior.focal, s->num_intrinsics()), nullptr,
                            s->BlockData(kLeftIntrinsics), s->BlockData(kRightIntrinsics)));
}

}  // namespace

Built Build(const SreData& data, RigState* s, Corrections* corr, const Selection& sel,
            const FreeLayout& layout, const SreSolveOptions& o) {
  Built b;
  b.problem = std::make_unique<ceres::Problem>(ceres::Problem::Options());
  ceres::Problem& P = *b.problem;
  ceres::LossFunction* loss = MakeLoss(o.robust);
  std::vector<bool> nav_used(corr->size(), false);
  AddSreResiduals(data, sel, s, corr, loss, &P, &b, &nav_used);
  AddNavPriors(data, nav_used, o, corr, &P, &b);
  AddCoplanarityResiduals(data, sel, s, loss, &P, &b);
  if (b.data_ids.empty()) delete loss;  // no residual block owns it
  SetRigBlocks(s, layout, o, &P, &b);
  return b;
}

// RMS (whitened) of the coplanarity residuals' smooth structure over the left image beyond what
// the free rig parameters absorb (uncertainty.h StructuredResidualRms; a polynomial field is the
// same in pixels as in normalised coordinates, so pixels / 1000 keep it well conditioned).
double StructuredCoplanarity(ceres::Problem& P, const Built& b, int num_threads) {
  if (b.coplanarity_ids.size() < 100 || b.free_blocks.empty()) return 0;
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = b.coplanarity_ids;
  eo.parameter_blocks = b.free_blocks;
  eo.apply_loss_function = true;
  eo.num_threads = num_threads;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  if (!P.Evaluate(eo, nullptr, &r, nullptr, &crs)) return 0;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row)
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) J(row, crs.cols[k]) = crs.values[k];
  const Eigen::Index n = static_cast<Eigen::Index>(r.size());
  Eigen::VectorXd u(n), v(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    u(i) = b.coplanarity_left_px[static_cast<size_t>(i)].x() / 1000;
    v(i) = b.coplanarity_left_px[static_cast<size_t>(i)].y() / 1000;
  }
  return StructuredResidualRms(PolynomialField(u, v, kSystematicFieldDegree), J,
                               Eigen::Map<const Eigen::VectorXd>(r.data(), n));
}

// Gauss-Newton information at the solution over [free rig parameters (layout order),
// navigation corrections], from the data rows (robust loss applied), the corrections' prior rows
// and the rig priors' rows apart (SolveInformation).
bool EvaluateInformation(ceres::Problem& P, const Built& b, const FreeLayout& layout,
                         int num_threads, SolveInformation* out) {
  if (b.data_ids.empty()) return false;
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = b.data_ids;
  eo.residual_blocks.insert(eo.residual_blocks.end(), b.nav_prior_ids.begin(),
                            b.nav_prior_ids.end());
  eo.residual_blocks.insert(eo.residual_blocks.end(), b.rig_prior_ids.begin(),
                            b.rig_prior_ids.end());
  eo.parameter_blocks = b.free_blocks;
  eo.parameter_blocks.insert(eo.parameter_blocks.end(), b.nav_blocks.begin(), b.nav_blocks.end());
  eo.apply_loss_function = true;
  eo.num_threads = num_threads;
  ceres::CRSMatrix J;
  if (!P.Evaluate(eo, nullptr, nullptr, nullptr, &J)) return false;
  const int n = static_cast<int>(layout.names.size());
  const int m = J.num_cols;
  if (m != n + 6 * static_cast<int>(b.nav_blocks.size())) return false;
  auto rows_of = [&](const std::vector<ceres::ResidualBlockId>& ids) {
    int rows = 0;
    for (ceres::ResidualBlockId id : ids)
      rows += P.GetCostFunctionForResidualBlock(id)->num_residuals();
    return rows;
  };
  const int data_rows = rows_of(b.data_ids);
  const int nav_end = data_rows + rows_of(b.nav_prior_ids);
  out->data = Eigen::MatrixXd::Zero(m, m);
  out->nav_prior = Eigen::MatrixXd::Zero(m, m);
  out->rig_prior = Eigen::MatrixXd::Zero(m, m);
  out->data_rows = data_rows;
  out->num_rig = n;
  for (int r = 0; r < J.num_rows; ++r) {
    Eigen::MatrixXd& H = r < data_rows ? out->data : r < nav_end ? out->nav_prior : out->rig_prior;
    for (int a = J.rows[r]; a < J.rows[r + 1]; ++a)
      for (int c = J.rows[r]; c < J.rows[r + 1]; ++c)
        H(J.cols[a], J.cols[c]) += J.values[a] * J.values[c];
  }
  out->structured_coplanarity = StructuredCoplanarity(P, b, num_threads);
  return true;
}

}  // namespace stereocal::selfcal::sre_internal
