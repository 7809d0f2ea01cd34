// KITTI's calibration files (calib_cam_to_cam.txt, calib_velo_to_cam.txt, calib_imu_to_velo.txt)
// and the frames derived from them (docs/kitti.md "Frames").
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/calibration_json.h"
#include "core/error.h"
#include "core/kitti.h"
#include "core/lens_model.h"
#include "core/version.h"

namespace stereocal::kitti {

namespace fs = std::filesystem;

namespace {

const char* const kCamToCam = "calib_cam_to_cam.txt";
const char* const kVeloToCam = "calib_velo_to_cam.txt";
const char* const kImuToVelo = "calib_imu_to_velo.txt";
// The prior 1-sigma of KITTI's rectified calibration (docs/kitti.md "Calibration" says why):
// focal lengths to a few 0.1 %, the principal point to about a pixel, the rig's rotation to a few
// 0.01 deg and its translation to a few millimetres.
constexpr double kFocalRelativeSigma = 0.003;
constexpr double kPrincipalPointSigmaPx = 1.0;
constexpr double kRigRotationSigmaRad = 0.03 * 3.14159265358979323846 / 180.0;
constexpr double kRigTranslationSigmaM = 0.002;
const char* const kSigmaNote =
    "assumed prior 1-sigma, not a covariance KITTI published: focal 0.3 %, principal point 1 px, "
    "right_from_left rotation 0.03 deg per axis, translation 2 mm per axis (docs/kitti.md)";
// KITTI prints its matrices with 7 significant digits: a rotation is orthonormal to ~1e-6.
constexpr double kRotationTolerance = 1e-4;

// "KEY: values" lines of one calibration file, with the file's name for the messages.
struct KeyFile {
  std::string path;
  std::map<std::string, std::string> values;

  std::vector<double> Numbers(const std::string& key, size_t count) const {
    auto it = values.find(key);
    if (it == values.end()) throw FileError(path, "key '" + key + "' is missing");
    std::istringstream in(it->second);
    std::vector<double> v;
    std::string token;
    while (in >> token) {
      char* end = nullptr;
      const double x = std::strtod(token.c_str(), &end);
      if (*end != '\0' || !std::isfinite(x))
        throw FileError(path, "key '" + key + "': '" + token + "' is not a finite number");
      v.push_back(x);
    }
    if (v.size() != count) {
      throw FileError(path, "key '" + key + "': " + std::to_string(v.size()) +
                                " numbers, expected " + std::to_string(count));
    }
    return v;
  }
  Eigen::Matrix3d Rotation(const std::string& key) const {
    const std::vector<double> v = Numbers(key, 9);
    Eigen::Matrix3d r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
    if (!(r.transpose() * r).isIdentity(kRotationTolerance) || r.determinant() < 0)
      throw FileError(path, "key '" + key + "' is not a rotation matrix");
    return r;
  }
  Rigid3 Transform() const {
    const std::vector<double> t = Numbers("T", 3);
    return Rigid3(Rotation("R"), Eigen::Vector3d(t[0], t[1], t[2]));
  }
};

KeyFile ReadKeyFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open (a KITTI calibration file is needed)");
  KeyFile f{path, {}};
  std::string line;
  while (std::getline(in, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    f.values[line.substr(0, colon)] = line.substr(colon + 1);
  }
  return f;
}

Eigen::Matrix<double, 3, 4> ProjectionMatrix(const KeyFile& f, const std::string& key) {
  const std::vector<double> v = f.Numbers(key, 12);
  Eigen::Matrix<double, 3, 4> p =
      Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(v.data());
  const bool pinhole = p(0, 0) > 0 && p(1, 1) > 0 && p(0, 1) == 0 && p(1, 0) == 0 && p(2, 0) == 0 &&
                       p(2, 1) == 0 && p(2, 2) == 1;
  if (!pinhole) throw FileError(f.path, "key '" + key + "' is not a rectified pinhole P = K [I|t]");
  return p;
}

// Camera N's S_0N, K_0N, D_0N, R_rect_0N when the file has them all (a sync drive's fixture may
// not: only the extract layout needs them).
void ReadRawCameras(const KeyFile& cam, CalibrationFiles* c) {
  for (int n = 0; n < 4; ++n) {
    const std::string suffix = "0" + std::to_string(n);
    std::string missing;
    for (const std::string key : {"S_", "K_", "D_", "R_rect_"}) {
      if (missing.empty() && !cam.values.count(key + suffix)) missing = key + suffix;
    }
    if (!missing.empty()) {
      c->raw_missing[n] = missing;
      continue;
    }
    RawCamera r;
    const std::vector<double> size = cam.Numbers("S_" + suffix, 2);
    r.width = static_cast<int>(size[0]);
    r.height = static_cast<int>(size[1]);
    if (r.width <= 0 || r.height <= 0)
      throw FileError(cam.path, "key 'S_" + suffix + "': not a positive image size");
    const std::vector<double> k = cam.Numbers("K_" + suffix, 9);
    r.k = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(k.data());
    if (!(r.k(0, 0) > 0 && r.k(1, 1) > 0 && r.k(2, 2) == 1))
      throw FileError(cam.path, "key 'K_" + suffix + "' is not a camera matrix");
    const std::vector<double> d = cam.Numbers("D_" + suffix, 5);
    std::copy(d.begin(), d.end(), r.d.begin());
    r.r_rect = cam.Rotation("R_rect_" + suffix);
    c->raw[n] = r;
  }
}

}  // namespace

Pair ParsePair(const std::string& text) {
  if (text == "grey") return Pair::kGrey;
  if (text == "colour") return Pair::kColour;
  throw InputError("--pair '" + text + "': expected grey or colour");
}

std::array<int, 2> PairCameras(Pair pair) {
  return pair == Pair::kGrey ? std::array<int, 2>{0, 1} : std::array<int, 2>{2, 3};
}

std::string FindCalibrationDir(const std::string& drive_dir) {
  const fs::path drive = fs::path(drive_dir).lexically_normal();
  const fs::path parent = (drive.filename().empty() ? drive.parent_path() : drive).parent_path();
  std::error_code ec;
  for (const fs::path& dir : {drive, parent}) {
    if (fs::is_regular_file(dir / kCamToCam, ec)) return dir.string();
  }
  throw FileError(drive_dir, std::string("no ") + kCamToCam + " in the drive folder or in " +
                                 (parent.empty() ? std::string(".") : parent.string()) +
                                 " (KITTI keeps the calib_*.txt files next to the drive folders)");
}

CalibrationFiles ReadCalibration(const std::string& dir) {
  const KeyFile cam = ReadKeyFile(dir + "/" + kCamToCam);
  const KeyFile velo = ReadKeyFile(dir + "/" + kVeloToCam);
  const KeyFile imu = ReadKeyFile(dir + "/" + kImuToVelo);
  CalibrationFiles c;
  c.dir = dir;
  if (cam.values.count("calib_time")) c.calib_time = cam.values.at("calib_time").substr(1);
  const std::vector<double> size = cam.Numbers("S_rect_00", 2);
  c.rect_width = static_cast<int>(size[0]);
  c.rect_height = static_cast<int>(size[1]);
  if (c.rect_width <= 0 || c.rect_height <= 0 || size[0] != c.rect_width)
    throw FileError(cam.path, "key 'S_rect_00': not a positive image size");
  c.r_rect_00 = cam.Rotation("R_rect_00");
  for (int n = 0; n < 4; ++n) c.p_rect[n] = ProjectionMatrix(cam, "P_rect_0" + std::to_string(n));
  c.cam0_from_velo = velo.Transform();
  c.velo_from_imu = imu.Transform();
  ReadRawCameras(cam, &c);
  return c;
}

Rigid3 RectNFromRect0(const CalibrationFiles& cal, int camera) {
  const Eigen::Matrix<double, 3, 4>& p = cal.p_rect.at(camera);
  const Eigen::Matrix3d k = p.leftCols<3>();
  return Rigid3(Eigen::Matrix3d::Identity(), k.inverse() * p.col(3));
}

Rigid3 LeftFromVelo(const CalibrationFiles& cal, Pair pair) {
  const Rigid3 rect0_from_cam0(cal.r_rect_00, Eigen::Vector3d::Zero());
  return RectNFromRect0(cal, PairCameras(pair)[0]) * rect0_from_cam0 * cal.cam0_from_velo;
}

Rigid3 BodyFromImu() {
  // x forward stays, y left -> right, z up -> down: a half turn about x.
  return Rigid3(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d::Zero());
}

Rigid3 BodyFromLeft(const CalibrationFiles& cal, Pair pair) {
  return BodyFromImu() * cal.velo_from_imu.Inverse() * LeftFromVelo(cal, pair).Inverse();
}

StereoRig RectifiedRig(const CalibrationFiles& cal, Pair pair) {
  const std::array<int, 2> n = PairCameras(pair);
  auto camera = [&](int index) {
    const Eigen::Matrix<double, 3, 4>& p = cal.p_rect[index];
    return CameraModel(LensModel::kPinhole, {p(0, 0), p(1, 1), p(0, 2), p(1, 2)}, cal.rect_width,
                       cal.rect_height);
  };
  StereoRig rig;
  rig.left = camera(n[0]);
  rig.right = camera(n[1]);
  rig.right_from_left = RectNFromRect0(cal, n[1]) * RectNFromRect0(cal, n[0]).Inverse();
  return rig;
}

namespace {

void AddParameter(CalibrationState* s, const std::string& name, double value, double sigma) {
  s->names.push_back(name);
  s->values.push_back(value);
  s->sigma.push_back(sigma);
}

CalibrationState PriorState(const StereoRig& rig) {
  CalibrationState s;
  for (const auto& [side, camera] : {std::pair{"left.", &rig.left}, {"right.", &rig.right}}) {
    const std::string prefix = side;
    AddParameter(&s, prefix + "fx", camera->fx(), kFocalRelativeSigma * camera->fx());
    AddParameter(&s, prefix + "fy", camera->fy(), kFocalRelativeSigma * camera->fy());
    AddParameter(&s, prefix + "cx", camera->cx(), kPrincipalPointSigmaPx);
    AddParameter(&s, prefix + "cy", camera->cy(), kPrincipalPointSigmaPx);
  }
  double rt[6];
  rig.right_from_left.ToRt(rt);
  const char* const rt_names[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
  for (int i = 0; i < 6; ++i) {
    AddParameter(&s, std::string("right_from_left.") + rt_names[i], rt[i],
                 i < 3 ? kRigRotationSigmaRad : kRigTranslationSigmaM);
  }
  const size_t n = s.names.size();
  s.covariance.assign(n, std::vector<double>(n, 0.0));
  for (size_t i = 0; i < n; ++i) s.covariance[i][i] = s.sigma[i] * s.sigma[i];
  s.covariance_note = kSigmaNote;
  return s;
}

}  // namespace

Calibration CalDirCalibration(const CalibrationFiles& cal, Pair pair) {
  const std::array<int, 2> n = PairCameras(pair);
  const std::string p_keys =
      "P_rect_0" + std::to_string(n[0]) + ", P_rect_0" + std::to_string(n[1]);
  Calibration out;
  out.rig = RectifiedRig(cal, pair);
  CalibrationInfo info;
  // Not "reference: ...": that names a board calibration, whose keys (residuals, per_view, ...)
  // this file does not have.
  info.method = "kitti: rectified calibration (" + std::string(kCamToCam) + " " + p_keys + ")";
  info.method_detail =
      "the rectified pinhole cameras of P_rect (no distortion, same orientation); "
      "right_from_left from the 4th columns of P_rect";
  info.software = CurrentSoftware();
  info.lens_model = LensModelName(LensModel::kPinhole);
  info.state = PriorState(out.rig);
  info.extra["source_calibration"] = {{"dir", cal.dir},
                                      {"calib_time", cal.calib_time},
                                      {"pair", pair == Pair::kGrey ? "grey" : "colour"},
                                      {"keys", p_keys},
                                      {"sigma_note", kSigmaNote}};
  out.info = ToJson(info);
  return out;
}

}  // namespace stereocal::kitti
