#include "core/lens_model.h"

#include <algorithm>
#include <cctype>

namespace stereocal {

int NumIntrinsics(LensModel model) {
  switch (model) {
    case LensModel::kPinhole:
      return 4;
    case LensModel::kOpenCV4:
      return 8;
    case LensModel::kOpenCV5:
      return 9;
    case LensModel::kOpenCV8:
      return 12;
  }
  return 0;
}

std::string LensModelName(LensModel model) {
  switch (model) {
    case LensModel::kPinhole:
      return "LENSMODEL_PINHOLE";
    case LensModel::kOpenCV4:
      return "LENSMODEL_OPENCV4";
    case LensModel::kOpenCV5:
      return "LENSMODEL_OPENCV5";
    case LensModel::kOpenCV8:
      return "LENSMODEL_OPENCV8";
  }
  return "LENSMODEL_UNKNOWN";
}

std::optional<LensModel> LensModelFromName(const std::string& name_in) {
  std::string name = name_in;
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (name.rfind("LENSMODEL_", 0) == 0) name = name.substr(10);
  if (name == "PINHOLE") return LensModel::kPinhole;
  if (name == "OPENCV4") return LensModel::kOpenCV4;
  if (name == "OPENCV5") return LensModel::kOpenCV5;
  if (name == "OPENCV8") return LensModel::kOpenCV8;
  return std::nullopt;
}

std::optional<LensModel> LensModelForDistortionCount(int n) {
  switch (n) {
    case 0:
      return LensModel::kPinhole;
    case 4:
      return LensModel::kOpenCV4;
    case 5:
      return LensModel::kOpenCV5;
    case 8:
      return LensModel::kOpenCV8;
    default:
      return std::nullopt;
  }
}

const char* IntrinsicName(int index) {
  static const char* kNames[kMaxIntrinsics] = {"fx", "fy", "cx", "cy", "k1", "k2",
                                               "p1", "p2", "k3", "k4", "k5", "k6"};
  return (index >= 0 && index < kMaxIntrinsics) ? kNames[index] : "?";
}

}  // namespace stereocal
