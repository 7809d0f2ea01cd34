#include "core/lens_model.h"

#include <algorithm>
#include <cctype>
#include <iterator>
#include <set>
#include <string>

#include "core/lens_models.h"

namespace stereocal {

int NumIntrinsics(LensModel model) {
  return VisitLensModel(model, [](auto m) { return decltype(m)::kNumParams; });
}

std::string LensModelName(LensModel model) {
  return VisitLensModel(model, [](auto m) { return std::string(decltype(m)::kName); });
}

std::optional<LensModel> LensModelFromName(const std::string& name_in) {
  std::string name = name_in;
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (name.rfind("LENSMODEL_", 0) != 0) name = "LENSMODEL_" + name;
  std::optional<LensModel> found;
  ForEachLensModel([&](auto m) {
    if (name == decltype(m)::kName) found = decltype(m)::kModel;
  });
  return found;
}

std::optional<LensModel> LensModelForDistortionCount(int n) {
  std::optional<LensModel> found;
  ForEachLensModel([&](auto m) {
    if (!found && n >= 0 && decltype(m)::kOpenCVDistortion == n) found = decltype(m)::kModel;
  });
  return found;
}

int OpenCVDistortionCount(LensModel model) {
  return VisitLensModel(model, [](auto m) { return decltype(m)::kOpenCVDistortion; });
}

std::string SupportedLensModels() {
  std::string out;
  ForEachLensModel(
      [&](auto m) { out += (out.empty() ? "" : ", ") + std::string(decltype(m)::kName); });
  return out;
}

std::string SupportedDistortionCounts() {
  std::set<int> counts;
  ForEachLensModel([&](auto m) {
    if (decltype(m)::kOpenCVDistortion >= 0) counts.insert(decltype(m)::kOpenCVDistortion);
  });
  std::string out;
  for (auto it = counts.begin(); it != counts.end(); ++it) {
    if (it != counts.begin()) out += std::next(it) == counts.end() ? " or " : ", ";
    out += std::to_string(*it);
  }
  return out;
}

const char* IntrinsicName(LensModel model, int index) {
  return VisitLensModel(model, [index](auto m) -> const char* {
    const auto& names = decltype(m)::kParamNames;
    return (index >= 0 && index < static_cast<int>(names.size())) ? names[index] : "?";
  });
}

}  // namespace stereocal
