// The lens-model registry: one struct per model, one list (`LensModels`), one dispatch
// (`VisitLensModel`). Every place that depends on the model (cost factories, both zhang backends,
// the readers and writers, CameraModel) visits the model's struct instead of switching on the
// enum or on a parameter count (mrcal has two 9-parameter models, OPENCV5 and CAHVOR: a count
// cannot name a model).
//
// A model struct M has
//   M::kModel              its LensModel enumerator
//   M::kName               mrcal's name ("LENSMODEL_OPENCV5"), used in every file
//   M::kNumParams          number of intrinsics, mrcal's order
//   M::kParamNames         their names ("fx", ..., "k3"), mrcal's spelling
//   M::kOpenCVDistortion   length of OpenCV's distCoeffs that holds the model exactly, -1 when
//                          OpenCV (and so opencv.yml, ROS and Kalibr) cannot represent it
//   M::kTypical            a typical mild lens (the tests' sample; not a default anywhere)
//   M::Project(params, p_cam, q), M::Unproject(params, q, &x, &y)
//                          templated on the scalar so ceres::Jet flows through them; false
//                          outside the model's valid domain (lens_model.h).
//
// How to add a model, in four steps:
//   1. Add its enumerator to `LensModel` (core/lens_model.h).
//   2. Write its struct below with the members listed above (Project/Unproject templated on T;
//      Unproject carries the implicit derivative for Jets, as lens::UndistortNormalized does).
//   3. Append the struct to `LensModels`. Names, counts, parsing, the cost factories (SRE,
//      epipolar), the zhang backends and every file reader/writer pick it up from here; a file
//      format that cannot hold it (kOpenCVDistortion = -1) refuses it by name.
//   4. Run `ctest -R core_unit_tests`: tests/core/lens_model_test.cc takes every registered model
//      through projection (against mrcal by kName, and cv::projectPoints when OpenCV has it),
//      Jacobians (central differences), the unproject round trip and every reader / writer.
#pragma once

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "core/lens_model.h"

namespace stereocal {

// Lookups that read the registry (lens_model.h has NumIntrinsics, LensModelName,
// LensModelFromName and LensModelForDistortionCount, also read from here).
// The length of OpenCV's distCoeffs for `model`; -1 when OpenCV cannot represent it.
int OpenCVDistortionCount(LensModel model);
// The registered models' names, comma-separated (for messages).
std::string SupportedLensModels();
// The lengths of OpenCV's distCoeffs that some registered model holds, ascending, e.g.
// "0, 4, 5 or 8" (for the readers' messages).
std::string SupportedDistortionCounts();
// The model's parameter names in mrcal's spelling, e.g. "fx" ... "k3"; "?" out of range.
const char* IntrinsicName(LensModel model, int index);

namespace lens {

// The OpenCV polynomial family (lens_model.h gives the formula), with `NDist` coefficients. The
// four mrcal/OpenCV models share the code and differ only in their count and names.
template <int NDist>
struct OpenCVPolynomial {
  static constexpr int kNumParams = 4 + NDist;
  static constexpr int kOpenCVDistortion = NDist;
  template <typename T>
  static bool Project(const T* params, const T* p_cam, T* q) {
    return lens::Project(kNumParams, params, p_cam, q);
  }
  template <typename T>
  static bool Unproject(const T* params, const T* q, T* x, T* y) {
    return lens::UndistortNormalized(kNumParams, params, q, x, y);
  }
};

struct Pinhole : OpenCVPolynomial<0> {
  static constexpr LensModel kModel = LensModel::kPinhole;
  static constexpr const char* kName = "LENSMODEL_PINHOLE";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"fx", "fy", "cx", "cy"};
  static constexpr std::array<double, kNumParams> kTypical = {1238, 1236, 612, 512};
};

struct OpenCV4 : OpenCVPolynomial<4> {
  static constexpr LensModel kModel = LensModel::kOpenCV4;
  static constexpr const char* kName = "LENSMODEL_OPENCV4";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"fx", "fy", "cx", "cy",
                                                                      "k1", "k2", "p1", "p2"};
  static constexpr std::array<double, kNumParams> kTypical = {1238,  1236, 612,   512,
                                                              -0.40, 0.22, 0.001, -0.001};
};

struct OpenCV5 : OpenCVPolynomial<5> {
  static constexpr LensModel kModel = LensModel::kOpenCV5;
  static constexpr const char* kName = "LENSMODEL_OPENCV5";
  static constexpr std::array<const char*, kNumParams> kParamNames = {"fx", "fy", "cx", "cy", "k1",
                                                                      "k2", "p1", "p2", "k3"};
  static constexpr std::array<double, kNumParams> kTypical = {1238, 1236,  612,    512,  -0.40,
                                                              0.22, 0.001, -0.001, -0.10};
};

struct OpenCV8 : OpenCVPolynomial<8> {
  static constexpr LensModel kModel = LensModel::kOpenCV8;
  static constexpr const char* kName = "LENSMODEL_OPENCV8";
  static constexpr std::array<const char*, kNumParams> kParamNames = {
      "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  static constexpr std::array<double, kNumParams> kTypical = {
      1238, 1236, 612, 512, -0.40, 0.22, 0.001, -0.001, -0.10, 0.05, 0.02, 0.01};
};

}  // namespace lens

// Every registered model, in the order names are listed in messages.
using LensModels = std::tuple<lens::Pinhole, lens::OpenCV4, lens::OpenCV5, lens::OpenCV8>;

// Every model fits the fixed-size buffers (kMaxIntrinsics) and names each of its parameters.
static_assert(std::apply(
                  [](auto... m) {
                    return ((decltype(m)::kNumParams <= kMaxIntrinsics &&
                             decltype(m)::kParamNames.size() == decltype(m)::kNumParams &&
                             decltype(m)::kTypical.size() == decltype(m)::kNumParams) &&
                            ...);
                  },
                  LensModels{}),
              "a registered lens model does not fit kMaxIntrinsics or misses names");

namespace lens::detail {
template <size_t I, typename F>
decltype(auto) VisitFrom(LensModel model, F&& f) {
  using M = std::tuple_element_t<I, LensModels>;
  if constexpr (I + 1 == std::tuple_size_v<LensModels>) {
    if (model != M::kModel) throw std::invalid_argument("unregistered lens model");
    return std::forward<F>(f)(M{});
  } else {
    if (model == M::kModel) return std::forward<F>(f)(M{});
    return VisitFrom<I + 1>(model, std::forward<F>(f));
  }
}
}  // namespace lens::detail

// Calls f(M{}) with the struct of `model` and returns what it returns (the same type for every
// model). The one dispatch on the model.
template <typename F>
decltype(auto) VisitLensModel(LensModel model, F&& f) {
  return lens::detail::VisitFrom<0>(model, std::forward<F>(f));
}

// Calls f(M{}) for every registered model, in list order.
template <typename F>
void ForEachLensModel(F&& f) {
  std::apply([&](auto... m) { (f(m), ...); }, LensModels{});
}

}  // namespace stereocal
