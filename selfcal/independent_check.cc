#include "selfcal/independent_check.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.h"
#include "selfcal/acceptance.h"

namespace stereocal::selfcal {

void CheckTolerances::Check() const {
  if (!(depth_scale_pct > 0 && yaw_deg > 0 && significant_sigmas > 0) ||
      !std::isfinite(depth_scale_pct + yaw_deg + significant_sigmas))
    throw InputError(
        "independent checks: tolerances and significant_sigmas must be finite and > 0");
}

namespace {

std::string ErrorText(const CheckedError& e, const std::string& unit) {
  const int digits = unit == "%" ? 2 : 4;
  return Fixed(e.error, digits) + " +- " + Fixed(e.sigma, digits) + " " + unit;
}

// The verdict of two measured errors (independent_check.h). The comparison's 1-sigma is the two
// errors' in quadrature (their noise is partly shared, so this is conservative).
void Judge(const CheckTolerances& t, CheckResult* c) {
  const double sigma = std::hypot(c->initial.sigma, c->updated.sigma);
  const double further = std::abs(c->updated.error) - std::abs(c->initial.error);
  const std::string figures = c->quantity + " error initial " + ErrorText(c->initial, c->unit) +
                              ", new " + ErrorText(c->updated, c->unit) + " (tolerance " +
                              Fixed(c->tolerance, c->unit == "%" ? 2 : 4) + " " + c->unit + ")";
  const bool decides_new = c->updated.sigma <= c->tolerance;
  if (further > t.significant_sigmas * sigma) {
    c->verdict = kContradicts;
    c->reason = c->name + " contradicts the change: the new calibration is " +
                Fixed(further / sigma, 1) + " sigma further from its " + c->quantity +
                " than the initial one; " + figures;
  } else if (decides_new && std::abs(c->updated.error) > c->tolerance && further > sigma) {
    c->verdict = kContradicts;
    c->reason = c->name + " contradicts the change: the new " + c->quantity +
                " is outside the tolerance and further than the initial one; " + figures;
  } else if (std::max(c->initial.sigma, c->updated.sigma) > c->tolerance) {
    c->verdict = kCannotDecide;
    c->reason = c->name + " cannot decide the " + c->quantity + ": its 1-sigma is wider than the " +
                "tolerance; " + figures;
  } else {
    c->verdict = kAgrees;
    c->reason = c->name + " agrees: " + figures;
  }
}

}  // namespace

CheckResult JudgeCheck(const std::string& name, const std::string& measures,
                       const std::string& quantity, const CheckedError& initial,
                       const CheckedError& updated, const CheckTolerances& t) {
  CheckResult c;
  c.name = name;
  c.measures = measures;
  c.quantity = quantity;
  c.unit = quantity == "yaw" ? "deg" : "%";
  c.initial = initial;
  c.updated = updated;
  c.tolerance = quantity == "yaw" ? t.yaw_deg : t.depth_scale_pct;
  for (const CheckedError* e : {&initial, &updated})
    if (e->measured && !(e->sigma > 0 && std::isfinite(e->sigma) && std::isfinite(e->error)))
      throw InputError("independent check " + name + ": " + quantity +
                       " needs a finite error and a sigma > 0");
  if (!initial.measured || !updated.measured) {
    c.verdict = kNotMeasured;
    c.reason = name + " could not measure the " + quantity + ": " +
               (initial.measured ? updated.note : initial.note);
    return c;
  }
  Judge(t, &c);
  return c;
}

std::vector<CheckResult> RunIndependentChecks(const IndependentChecks& checks,
                                              const StereoRig& initial, const StereoRig& updated,
                                              const CheckTolerances& tolerances) {
  std::vector<CheckResult> rows;
  for (const auto& check : checks) {
    const CheckMeasurement a = check->Measure(initial), b = check->Measure(updated);
    const std::pair<const char*, CheckedError CheckMeasurement::*> quantities[] = {
        {"depth_scale", &CheckMeasurement::depth_scale},
        {"yaw", &CheckMeasurement::yaw},
        {"baseline_scale", &CheckMeasurement::baseline_scale}};
    for (const auto& [quantity, member] : quantities) {
      const CheckedError &ea = a.*member, &eb = b.*member;
      if (ea.measured || eb.measured || !ea.note.empty())
        rows.push_back(JudgeCheck(check->Name(), check->Measures(), quantity, ea, eb, tolerances));
    }
  }
  return rows;
}

nlohmann::json CheckResult::ToJson() const {
  auto error = [](const CheckedError& e) {
    if (!e.measured) return nlohmann::json{{"measured", false}, {"note", e.note}};
    return nlohmann::json{{"measured", true}, {"error", e.error}, {"sigma", e.sigma}};
  };
  return {{"name", name},           {"measures", measures},      {"quantity", quantity},
          {"unit", unit},           {"initial", error(initial)}, {"new", error(updated)},
          {"tolerance", tolerance}, {"verdict", verdict},        {"reason", reason}};
}

}  // namespace stereocal::selfcal
