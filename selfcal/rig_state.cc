#include "selfcal/rig_state.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/lens_models.h"

namespace stereocal::selfcal {

namespace {
Eigen::Matrix3d LeftFromRight(const double* rpy) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(rpy[kYaw], Vector3d::UnitY()) * AngleAxisd(rpy[kPitch], Vector3d::UnitX()) *
          AngleAxisd(rpy[kRoll], Vector3d::UnitZ()))
      .toRotationMatrix();
}
}  // namespace

RigState RigState::FromRig(const StereoRig& rig) {
  RigState s;
  s.lens = rig.left.lens;
  if (rig.right.lens != rig.left.lens) {
    throw InputError("selfcal: left and right cameras use different lens models (" +
                     LensModelName(rig.left.lens) + ", " + LensModelName(rig.right.lens) + ")");
  }
  s.width = rig.left.width;
  s.height = rig.left.height;
  s.left = rig.left.intrinsics;
  s.right = rig.right.intrinsics;
  const Eigen::Matrix3d R_lr = rig.right_from_left.RotationMatrix().transpose();
  const Eigen::Vector3d c_r = -(R_lr * rig.right_from_left.translation);
  // R = Ry(yaw) Rx(pitch) Rz(roll): R(1,2) = -sin(pitch), R(1,0)/R(1,1) = tan(roll),
  // R(0,2)/R(2,2) = tan(yaw).
  s.rotation[kPitch] = std::asin(std::clamp(-R_lr(1, 2), -1.0, 1.0));
  s.rotation[kRoll] = std::atan2(R_lr(1, 0), R_lr(1, 1));
  s.rotation[kYaw] = std::atan2(R_lr(0, 2), R_lr(2, 2));
  s.baseline_length = c_r.norm();
  s.baseline_sign = c_r.x() >= 0 ? 1.0 : -1.0;
  s.baseline_dir[kTy] = c_r.y();
  s.baseline_dir[kTz] = c_r.z();
  return s;
}

StereoRig RigState::ToRig() const {
  StereoRig rig;
  rig.left = CameraModel(lens, left, width, height);
  rig.right = CameraModel(lens, right, width, height);
  const Eigen::Matrix3d R_lr = LeftFromRight(rotation);
  const double ty = baseline_dir[kTy], tz = baseline_dir[kTz];
  const double x2 = baseline_length * baseline_length - ty * ty - tz * tz;
  const Eigen::Vector3d c_r(baseline_sign * std::sqrt(std::max(0.0, x2)), ty, tz);
  rig.right_from_left =
      Rigid3(Eigen::Matrix3d(R_lr.transpose()), Eigen::Vector3d(-(R_lr.transpose() * c_r)));
  return rig;
}

int RigState::BlockSize(int block) const {
  switch (block) {
    case kLeftIntrinsics:
    case kRightIntrinsics:
      return num_intrinsics();
    case kRotation:
      return 3;
    case kBaselineDir:
    case kTiming:
      return 2;
    case kRightWarp:
      return 1;
  }
  return 0;
}

double* RigState::BlockData(int block) {
  switch (block) {
    case kLeftIntrinsics:
      return left.data();
    case kRightIntrinsics:
      return right.data();
    case kRotation:
      return rotation;
    case kBaselineDir:
      return baseline_dir;
    case kTiming:
      return timing;
    case kRightWarp:
      return right_warp;
  }
  return nullptr;
}

const double* RigState::BlockData(int block) const {
  return const_cast<RigState*>(this)->BlockData(block);
}

std::vector<ParamRef> AllParams(LensModel lens) {
  std::vector<ParamRef> out;
  const int n = NumIntrinsics(lens);
  for (int cam = 0; cam < 2; ++cam) {
    for (int i = 0; i < n; ++i) {
      out.push_back({std::string(cam == 0 ? "left." : "right.") + IntrinsicName(lens, i),
                     cam == 0 ? kLeftIntrinsics : kRightIntrinsics, i});
    }
  }
  out.push_back({"roll", kRotation, kRoll});
  out.push_back({"pitch", kRotation, kPitch});
  out.push_back({"yaw", kRotation, kYaw});
  out.push_back({"ty", kBaselineDir, kTy});
  out.push_back({"tz", kBaselineDir, kTz});
  out.push_back({"nav_dt", kTiming, kNavDt});
  out.push_back({"right_dt", kTiming, kRightDt});
  out.push_back({"right.vertical_saddle", kRightWarp, kVerticalSaddle});
  return out;
}

std::optional<ParamRef> FindParam(LensModel lens, const std::string& name) {
  for (const ParamRef& p : AllParams(lens))
    if (p.name == name) return p;
  return std::nullopt;
}

double GetParam(const RigState& s, const ParamRef& p) { return s.BlockData(p.block)[p.offset]; }
void SetParam(RigState* s, const ParamRef& p, double v) { s->BlockData(p.block)[p.offset] = v; }

std::string DisplayName(const std::string& name) {
  if (name == "roll" || name == "pitch" || name == "yaw") return "relative " + name;
  if (name == "ty") return "baseline y";
  if (name == "tz") return "baseline z";
  if (name == "nav_dt") return "navigation clock offset";
  if (name == "right_dt") return "right camera delay";
  if (name == "right.vertical_saddle") return "right vertical saddle";
  std::string s = name;
  std::replace(s.begin(), s.end(), '.', ' ');
  return s;
}

namespace {

// The rig parameters a --free group names, whatever the method (the method then refuses what it
// cannot estimate): a group means the same coordinates in both methods.
std::vector<std::string> FreeGroup(LensModel lens, const std::string& tok) {
  std::vector<std::string> out;
  if (tok == "right.principal_point") return {"right.cx", "right.cy"};
  if (tok == "right.focal_ratio") return {tok};  // right.fy / left.fy (the epipolar method's)
  for (const ParamRef& p : AllParams(lens)) {
    const bool intr = p.block == kLeftIntrinsics || p.block == kRightIntrinsics;
    const std::string base = intr ? p.name.substr(p.name.find('.') + 1) : p.name;
    bool take = false;
    if (tok == "intrinsics")
      take = intr;
    else if (tok == "extrinsics")
      take = p.block == kRotation || p.block == kBaselineDir;
    else if (tok == "timing")
      take = p.block == kTiming;
    else if (tok == "distortion")
      take = intr && base[0] == 'k';
    else if (tok == "left" || tok == "right")
      take = intr && p.name.rfind(tok + ".", 0) == 0;
    else if (tok == "rotation")
      take = p.block == kRotation;
    else if (tok == "baseline")
      take = p.block == kBaselineDir;
    else
      take = p.name == tok || (intr && base == tok);
    if (take) out.push_back(p.name);
  }
  return out;
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// What one --free token names for `method` ("default" and "all" are the method's own sets).
std::vector<std::string> FreeToken(const FreeCoordinates& method, LensModel lens,
                                   const std::string& tok, bool remove) {
  if (tok == "default") return method.defaults;
  if (tok == "all") return method.all;
  std::vector<std::string> names =
      Contains(method.names, tok) ? std::vector<std::string>{tok} : FreeGroup(lens, tok);
  if (names.empty())
    throw InputError("--free: unknown parameter or group '" + tok + "' for " + LensModelName(lens) +
                     " (use e.g. " + method.example + ")");
  if (remove) return names;  // removing what the method does not estimate changes nothing
  for (const std::string& n : names) {
    if (Contains(method.names, n)) continue;
    std::string which;
    for (const std::string& m : method.names) which += " " + m;
    throw InputError("--free: '" + n + "'" + (n == tok ? "" : " (in '" + tok + "')") +
                     " cannot be estimated by --method " + method.method + ", which estimates" +
                     which);
  }
  return names;
}

}  // namespace

std::vector<std::string> ParseFree(const FreeCoordinates& method, LensModel lens,
                                   const std::string& spec) {
  std::vector<std::string> free;
  std::stringstream ss(spec);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    tok.erase(0, tok.find_first_not_of(" \t"));
    tok.erase(tok.find_last_not_of(" \t") + 1);
    if (tok.empty()) continue;
    const bool remove = tok[0] == '-';
    if (remove) tok = tok.substr(1);
    for (const std::string& n : FreeToken(method, lens, tok, remove)) {
      auto it = std::find(free.begin(), free.end(), n);
      if (remove && it != free.end()) free.erase(it);
      if (!remove && it == free.end()) free.push_back(n);
    }
  }
  // In the method's order, so reports are stable.
  std::vector<std::string> ordered;
  for (const std::string& n : method.names)
    if (Contains(free, n)) ordered.push_back(n);
  if (ordered.empty()) throw InputError("--free: '" + spec + "' leaves no free parameter");
  return ordered;
}

FreeCoordinates SreFreeCoordinates(LensModel lens) {
  FreeCoordinates c;
  c.method = "sre";
  for (const ParamRef& p : AllParams(lens)) {
    c.names.push_back(p.name);
    if (p.block == kTiming) continue;
    c.all.push_back(p.name);  // with the saddle: "all" never frees less than "default"
    const std::string base = p.name.substr(p.name.find('.') + 1);
    const bool intr = p.block == kLeftIntrinsics || p.block == kRightIntrinsics;
    if (!intr || base == "fx" || base == "fy" || base == "cx" || base == "cy" || base == "k1" ||
        base == "k2" || base == "k3")
      c.defaults.push_back(p.name);
  }
  c.example =
      "default, all, intrinsics, extrinsics, rotation, baseline, left.fx, yaw, ty, nav_dt, "
      "right_dt, timing, right.vertical_saddle";
  return c;
}

std::vector<std::string> ParseFreeParams(LensModel lens, const std::string& spec) {
  return ParseFree(SreFreeCoordinates(lens), lens, spec);
}

double DefaultDriftSigma(const std::string& name, const RigState& ref) {
  const std::string base =
      name.find('.') != std::string::npos ? name.substr(name.find('.') + 1) : name;
  const std::vector<double>& intr = name.rfind("right.", 0) == 0 ? ref.right : ref.left;
  if (base == "fx") return 0.005 * intr[0];
  if (base == "fy") return 0.005 * intr[1];
  if (base == "cx" || base == "cy") return 0.1;
  if (base == "k1") return 0.002;
  if (base == "k2") return 0.005;
  if (base == "k3") return 0.01;
  if (base == "p1" || base == "p2") return 0.002;
  if (base == "k4" || base == "k5" || base == "k6") return 0.1;
  if (base == "roll" || base == "pitch" || base == "yaw") return 0.2 / kRadToDeg;
  if (base == "ty" || base == "tz") return 0.01;
  // Camera and navigation clocks: synchronised to a few milliseconds by the logger; 20 ms is a
  // loose bound (a 25 ms nav offset is the largest the campaign injects).
  if (base == "nav_dt" || base == "right_dt") return 0.02;
  // The right image's vertical saddle (docs/selfcal.md): 0 mean, 0.02 covers the c the KITTI
  // drives show (docs/real-data.md) at half a sigma, so the data decide wherever they see it.
  if (name == "right.vertical_saddle") return 0.02;
  return 1.0;
}

}  // namespace stereocal::selfcal
