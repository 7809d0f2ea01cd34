#include "selfcal/estimator.h"

#include <ceres/loss_function.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace stereocal::selfcal {

RobustLoss RobustLoss::Parse(const std::string& spec) {
  RobustLoss l;
  if (spec == "none") {
    l.kind = Kind::kNone;
    return l;
  }
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  if (kind == "cauchy")
    l.kind = Kind::kCauchy;
  else if (kind == "huber")
    l.kind = Kind::kHuber;
  else
    throw InputError("--robust: '" + spec + "' is not cauchy:S, huber:S or none");
  if (colon != std::string::npos) {
    try {
      size_t used = 0;
      l.scale = std::stod(spec.substr(colon + 1), &used);
      if (used != spec.size() - colon - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw InputError("--robust: scale in '" + spec + "' is not a number");
    }
  }
  if (!(l.scale > 0)) throw InputError("--robust: scale must be positive in '" + spec + "'");
  return l;
}

std::string RobustLoss::ToString() const {
  if (kind == Kind::kNone) return "none";
  std::ostringstream s;
  s << (kind == Kind::kCauchy ? "cauchy:" : "huber:") << scale;
  return s.str();
}

ceres::LossFunction* MakeLoss(const RobustLoss& robust) {
  if (robust.kind == RobustLoss::Kind::kCauchy) return new ceres::CauchyLoss(robust.scale);
  if (robust.kind == RobustLoss::Kind::kHuber) return new ceres::HuberLoss(robust.scale);
  return nullptr;
}

double UpperMedian(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

}  // namespace stereocal::selfcal
