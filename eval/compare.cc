#include "eval/compare.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/lens_models.h"
#include "eval/output_files.h"
#include "eval/summary.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

void PrepareOutputDir(const std::string& dir, bool force) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw FileError(dir, "exists and is not a directory");
    if (!fs::is_empty(dir, ec) && !force)
      throw OverwriteRefused(dir, ExistingOutput::kNonEmptyFolder);
  }
  fs::create_directories(dir, ec);
  if (ec) throw FileError(dir, "cannot create: " + ec.message());
}

namespace {

std::string Normalise(const std::string& s) {
  std::string r;
  for (char c : s)
    if (std::isalnum(static_cast<unsigned char>(c)))
      r += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

// calibration.json layouts differ between backends; accepts {"state": {"names", "values",
// "sigma"|"one_sigma"|"stddev"}} or the same keys at the top level, or {"parameters": [{"name",
// "value", "sigma"}]}. Returns normalised name -> sigma.
std::map<std::string, double> SigmaByName(const nlohmann::json& info) {
  std::map<std::string, double> out;
  auto from = [&](const nlohmann::json& j) {
    if (!j.is_object()) return;
    if (j.contains("names") && j["names"].is_array()) {
      for (const char* key :
           {"sigma", "one_sigma", "sigmas", "stddev", "std", "1-sigma", "sigma_1"}) {
        if (j.contains(key) && j[key].is_array() && j[key].size() == j["names"].size()) {
          for (size_t i = 0; i < j["names"].size(); ++i)
            if (j["names"][i].is_string() && j[key][i].is_number())
              out[Normalise(j["names"][i].get<std::string>())] = j[key][i].get<double>();
          return;
        }
      }
    }
    if (j.contains("parameters") && j["parameters"].is_array()) {
      for (const auto& p : j["parameters"]) {
        if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) continue;
        for (const char* key : {"sigma", "one_sigma", "stddev"})
          if (p.contains(key) && p[key].is_number())
            out[Normalise(p["name"].get<std::string>())] = p[key].get<double>();
      }
    }
  };
  from(info);
  if (info.is_object())
    for (const char* key : {"state", "result", "estimate"})
      if (info.contains(key)) from(info[key]);
  return out;
}

double FindSigma(const std::map<std::string, double>& sigmas,
                 const std::vector<std::string>& aliases) {
  for (const auto& a : aliases) {
    auto it = sigmas.find(Normalise(a));
    if (it != sigmas.end()) return it->second;
  }
  return -1;
}

}  // namespace

std::vector<ParameterRow> ParameterTable(const Calibration& cal) {
  const auto sigmas = SigmaByName(cal.info);
  std::vector<ParameterRow> rows;
  auto cam = [&](const CameraModel& c, const std::string& side, const std::string& alt) {
    for (size_t i = 0; i < c.intrinsics.size(); ++i) {
      const std::string p = IntrinsicName(c.lens, static_cast<int>(i));
      rows.push_back(
          {side + "." + p, c.intrinsics[i],
           FindSigma(sigmas, {side + "." + p, side + "_" + p, p + "_" + side, alt + "." + p,
                              alt + "_" + p, p + "_" + alt, p + (side == "left" ? "0" : "1"),
                              p + (side == "left" ? "l" : "r")})});
    }
  };
  cam(cal.rig.left, "left", "cam0");
  if (cal.has_right) {
    cam(cal.rig.right, "right", "cam1");
    double rt[6];
    cal.rig.right_from_left.ToRt(rt);
    const char* rn[3] = {"rx", "ry", "rz"};
    const char* tn[3] = {"tx", "ty", "tz"};
    for (int i = 0; i < 3; ++i) {
      // sigma in calibration.json is taken to be in radians for rotations (converted).
      double s = FindSigma(
          sigmas, {std::string("extr.") + rn[i], std::string("r_") + rn[i][1], rn[i],
                   std::string("right_from_left.") + rn[i], std::string("rt") + std::to_string(i)});
      rows.push_back({std::string("extr.") + rn[i] + "_deg", rt[i] * 180.0 / M_PI,
                      s >= 0 ? s * 180.0 / M_PI : -1});
    }
    for (int i = 0; i < 3; ++i) {
      rows.push_back(
          {std::string("extr.") + tn[i] + "_m", rt[3 + i],
           FindSigma(sigmas, {std::string("extr.") + tn[i], tn[i], std::string("t_") + tn[i][1],
                              std::string("right_from_left.") + tn[i],
                              std::string("rt") + std::to_string(3 + i)})});
    }
  }
  return rows;
}

void CompareOptions::Check() const {
  if (a.empty() || b.empty()) throw InputError("compare: --a and --b are required");
  if (out.empty()) throw InputError("compare: --out is required");
  diff.Check();
  opencv.Check();
}

namespace {

nlohmann::json ParameterDiffs(const std::vector<ParameterRow>& ta,
                              const std::vector<ParameterRow>& tb, std::ostringstream* csv) {
  nlohmann::json params = nlohmann::json::array();
  *csv << "#name,a,sigma_a,b,sigma_b,b_minus_a,diff_over_sigma\n";
  csv->precision(12);
  for (const auto& ra : ta) {
    for (const auto& rb : tb) {
      if (ra.name != rb.name) continue;
      const double d = rb.value - ra.value;
      const double s = std::hypot(std::max(ra.sigma, 0.0), std::max(rb.sigma, 0.0));
      nlohmann::json p = {{"name", ra.name}, {"a", ra.value}, {"b", rb.value}, {"b_minus_a", d}};
      p["sigma_a"] = ra.sigma >= 0 ? nlohmann::json(ra.sigma) : nlohmann::json(nullptr);
      p["sigma_b"] = rb.sigma >= 0 ? nlohmann::json(rb.sigma) : nlohmann::json(nullptr);
      p["diff_over_sigma"] = s > 0 ? nlohmann::json(d / s) : nlohmann::json(nullptr);
      params.push_back(p);
      *csv << ra.name << "," << ra.value << "," << ra.sigma << "," << rb.value << "," << rb.sigma
           << "," << d << "," << (s > 0 ? d / s : std::nan("")) << "\n";
    }
  }
  return params;
}

nlohmann::json CompareCamera(const CameraModel& a, const CameraModel& b, const CompareOptions& o,
                             const std::string& side) {
  const ProjectionDiffResult d = ProjectionDiff(a, b, o.diff);
  WriteProjectionDiffCsv(o.out + "/projection_diff_" + side + ".csv", d);
  WriteProjectionDiffPng(o.out + "/projection_diff_" + side + ".png", d, side);
  return ToJson(SummarizeProjectionDiff(d));
}

}  // namespace

nlohmann::json RunCompare(const CompareOptions& o) {
  o.Check();
  const Calibration ca = ReadAnyCalibration(o.a, o.opencv);
  const Calibration cb = ReadAnyCalibration(o.b, o.opencv);
  if (!ca.rig.left.SameSize(cb.rig.left) ||
      (ca.has_right && cb.has_right && !ca.rig.right.SameSize(cb.rig.right))) {
    throw InputError(o.b + ": image size " + std::to_string(cb.rig.left.width) + "x" +
                     std::to_string(cb.rig.left.height) + " differs from " + o.a + " (" +
                     std::to_string(ca.rig.left.width) + "x" + std::to_string(ca.rig.left.height) +
                     ")");
  }
  PrepareOutputDir(o.out, o.force);
  std::ostringstream csv;
  nlohmann::json j;
  const nlohmann::json params = ParameterDiffs(ParameterTable(ca), ParameterTable(cb), &csv);
  WriteOutputText(o.out + "/parameters.csv", csv.str());
  j["left"] = CompareCamera(ca.rig.left, cb.rig.left, o, "left");
  j["right"] = ca.has_right && cb.has_right ? CompareCamera(ca.rig.right, cb.rig.right, o, "right")
                                            : nlohmann::json(nullptr);
  j["parameters"] = params;
  WriteOutputText(o.out + "/compare.json", j.dump(2) + "\n");
  return j;
}

}  // namespace stereocal::eval
