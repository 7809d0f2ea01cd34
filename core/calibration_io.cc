// mrcal .cameramodel files, the calibration folder (CALDIR), format detection.
//
// The .cameramodel reader is a small parser for the Python-literal subset mrcal files use (dicts,
// lists, tuples, strings, bytes, numbers, True/False/None, comments). libmrcal has a reader
// (mrcal_read_cameramodel_string) but stereocal_core does not link libmrcal, its messages do not
// say what is wrong, and it cannot report which key is missing; the tests check that libmrcal and
// python3-mrcal read what we write.
#include "core/calibration_io.h"

#include <unistd.h>

#include <Eigen/SVD>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/atomic_file.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "core/python_literal.h"
#include "core/version.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace io_internal {

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "does not exist");
  if (fs::is_directory(path, ec)) throw FileError(path, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw FileError(path, "read error");
  return s.str();
}

void CheckCamera(const CameraModel& camera, const std::string& path, const std::string& which) {
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    throw FileError(path, which + " camera: " + e.what());
  }
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& R, const std::string& path,
                                const std::string& what) {
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (!(err <= 1e-5) || R.determinant() < 0) {
    throw FileError(path, "'" + what + "' is not a rotation matrix (|R^T R - I| = " +
                              FormatDouble(err) + ", det = " + FormatDouble(R.determinant()) + ")");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

namespace {

// mrcal's comment above the blob (cameramodel.py _write), so a reader of our file sees the same.
const char kOptimizationInputsComment[] =
    "    # The optimization inputs contain all the data used to compute this model.\n"
    "    # This contains ALL the observations for ALL the cameras in the solve. They are used\n"
    "    # to compute projection uncertainties, to visualize the calibration-time geometry and\n"
    "    # to re-run the original optimization. Stored in binary, compressed, and encoded to\n"
    "    # ascii in base-85. Modifying the intrinsics of the model invalidates them.\n";

void WriteNumberList(std::ostringstream& s, const char* key, const std::vector<double>& values) {
  s << "    '" << key << "': [";
  for (double v : values) s << " " << FormatDouble(v) << ",";
  s << " ],\n\n";
}

void WriteValidIntrinsicsRegion(std::ostringstream& s, const std::vector<Eigen::Vector2d>& region) {
  s << "    'valid_intrinsics_region': [\n";
  for (const Eigen::Vector2d& p : region)
    s << "    [ " << FormatDouble(p.x()) << ", " << FormatDouble(p.y()) << " ],\n";
  s << "],\n\n";
}

}  // namespace

std::string MrcalCameraModelText(const CameraModel& camera, const Rigid3& cam_from_ref,
                                 const std::string& note, const MrcalSolveRecord& solve_in) {
  // Layout of mrcal's own Python writer (cameramodel.py _write), which libmrcal's C parser and
  // python3-mrcal both read; only the number format differs (17 digits instead of 10).
  const MrcalSolveRecord solve = solve_in.Describes(camera) ? solve_in : MrcalSolveRecord();
  std::ostringstream s;
  s << "# Written by stereocal " << SoftwareVersion() << " (" << SoftwareGit() << ")\n";
  std::istringstream lines(note);
  std::string line;
  while (std::getline(lines, line)) s << "# " << line << "\n";
  if (solve.optimization_inputs.empty())
    s << "# no optimization_inputs: this model is not the result of a mrcal solve (or its\n"
         "# intrinsics changed since), so mrcal's uncertainty tools cannot use it\n";
  s << "{\n";
  s << "    'lensmodel':  '" << LensModelName(camera.lens) << "',\n\n";
  s << "    # intrinsics are fx,fy,cx,cy,distortion0,distortion1,....\n";
  WriteNumberList(s, "intrinsics", camera.intrinsics);
  if (solve.has_valid_intrinsics_region)
    WriteValidIntrinsicsRegion(s, solve.valid_intrinsics_region);
  double rt[6];
  cam_from_ref.ToRt(rt);
  s << "    # extrinsics are rt_fromref\n";
  WriteNumberList(s, "extrinsics", std::vector<double>(rt, rt + 6));
  s << "    'imagersize': [ " << camera.width << ", " << camera.height << ", ],\n";
  if (!solve.optimization_inputs.empty()) {
    s << "\n    'icam_intrinsics': " << solve.icam_intrinsics << ",\n\n";
    s << kOptimizationInputsComment;
    s << "    'optimization_inputs': b'" << solve.optimization_inputs << "',\n";
  }
  s << "}\n";
  return s.str();
}

}  // namespace io_internal

using io_internal::FormatDouble;

// --- mrcal .cameramodel ------------------------------------------------------------------------

namespace {

std::vector<double> NumberList(const PyValue& v, const std::string& key, const std::string& path) {
  if (v.kind != PyValue::Kind::kList) {
    throw FileError(path, "'" + key + "' (line " + std::to_string(v.line) +
                              ") must be a list, found " + PyKindName(v.kind));
  }
  std::vector<double> out;
  for (size_t i = 0; i < v.items.size(); ++i) {
    const PyValue& item = v.items[i];
    if (item.kind != PyValue::Kind::kNumber) {
      throw FileError(path, "'" + key + "'[" + std::to_string(i) + "] (line " +
                                std::to_string(item.line) + ") must be a number, found " +
                                PyKindName(item.kind));
    }
    if (!std::isfinite(item.number)) {
      throw FileError(path, "'" + key + "'[" + std::to_string(i) + "] (line " +
                                std::to_string(item.line) + ") is not finite (" + item.text + ")");
    }
    out.push_back(item.number);
  }
  return out;
}

// mrcal's optional keys: the solve blob (kept as text), the camera's index in it, and the
// valid-intrinsics contour. mrcal's reader refuses optimization_inputs without icam_intrinsics.
MrcalSolveRecord ReadSolveRecord(const PyValue& root, const std::string& path,
                                 const CameraModel& camera) {
  MrcalSolveRecord solve;
  solve.intrinsics = camera.intrinsics;
  if (const PyValue* oi = root.Find("optimization_inputs")) {
    if (oi->kind != PyValue::Kind::kBytes)
      throw FileError(path, std::string("'optimization_inputs' must be a byte string, found ") +
                                PyKindName(oi->kind));
    const PyValue* icam = root.Find("icam_intrinsics");
    if (!icam || icam->kind != PyValue::Kind::kNumber || !icam->is_integer || icam->number < 0)
      throw FileError(path, "'optimization_inputs' needs 'icam_intrinsics', an integer >= 0");
    solve.optimization_inputs = oi->text;
    solve.icam_intrinsics = static_cast<int>(icam->number);
  }
  if (const PyValue* region = root.Find("valid_intrinsics_region")) {
    if (region->kind != PyValue::Kind::kList)
      throw FileError(path, std::string("'valid_intrinsics_region' must be a list, found ") +
                                PyKindName(region->kind));
    solve.has_valid_intrinsics_region = true;
    for (const PyValue& point : region->items) {
      const std::vector<double> xy = NumberList(point, "valid_intrinsics_region", path);
      if (xy.size() != 2)
        throw FileError(path, "'valid_intrinsics_region' (line " + std::to_string(point.line) +
                                  "): each point must be [x, y]");
      solve.valid_intrinsics_region.emplace_back(xy[0], xy[1]);
    }
  }
  return solve;
}

}  // namespace

MrcalCameraModel ReadMrcalCameraModel(const std::string& path) {
  const std::string text = io_internal::ReadTextFile(path);
  const PyValue root = ParsePythonLiteral(text, path, ".cameramodel");
  if (root.kind != PyValue::Kind::kDict) {
    throw FileError(path,
                    std::string("malformed .cameramodel: the top level must be a dict, found ") +
                        PyKindName(root.kind));
  }
  auto require = [&](const std::string& key,
                     std::initializer_list<const char*> legacy = {}) -> const PyValue& {
    if (const PyValue* v = root.Find(key)) return *v;
    for (const char* alt : legacy)  // names of older mrcal versions, as mrcal itself accepts
      if (const PyValue* v = root.Find(alt)) return *v;
    throw FileError(path, "missing key '" + key + "' in .cameramodel");
  };

  const PyValue& lens_v = require("lensmodel", {"distortion_model", "lens_model"});
  if (lens_v.kind != PyValue::Kind::kString) {
    throw FileError(path,
                    std::string("'lensmodel' must be a string, found ") + PyKindName(lens_v.kind));
  }
  std::string lens_name = lens_v.text;
  if (lens_name.rfind("DISTORTION_", 0) == 0) lens_name = "LENSMODEL_" + lens_name.substr(11);
  const std::optional<LensModel> lens =
      lens_name.rfind("LENSMODEL_", 0) == 0 ? LensModelFromName(lens_name) : std::nullopt;
  if (!lens) {
    throw FileError(path, "unknown or unsupported lens model '" + lens_v.text +
                              "' (stereocal supports " + SupportedLensModels() + ")");
  }

  MrcalCameraModel out;
  out.camera.lens = *lens;
  out.camera.intrinsics = NumberList(require("intrinsics"), "intrinsics", path);
  const int n = NumIntrinsics(*lens);
  if (static_cast<int>(out.camera.intrinsics.size()) != n) {
    throw FileError(path, LensModelName(*lens) + " has " + std::to_string(n) +
                              " intrinsics, but 'intrinsics' has " +
                              std::to_string(out.camera.intrinsics.size()));
  }

  const std::vector<double> rt = NumberList(require("extrinsics"), "extrinsics", path);
  if (rt.size() != 6) {
    throw FileError(
        path, "'extrinsics' must have 6 values (rt_cam_ref), has " + std::to_string(rt.size()));
  }
  out.cam_from_ref = Rigid3::FromRt(rt.data());

  const PyValue& size_v = require("imagersize");
  const std::vector<double> size = NumberList(size_v, "imagersize", path);
  if (size.size() != 2) {
    throw FileError(path, "'imagersize' must have 2 values (width, height), has " +
                              std::to_string(size.size()));
  }
  for (int i = 0; i < 2; ++i) {
    // mrcal accepts integer-valued floats (1224.0) here.
    if (!(size[i] >= 1) || size[i] > 1e6 || size[i] != std::floor(size[i])) {
      throw FileError(
          path, "'imagersize' must be two positive integers, found '" + size_v.items[i].text + "'");
    }
  }
  out.camera.width = static_cast<int>(size[0]);
  out.camera.height = static_cast<int>(size[1]);
  io_internal::CheckCamera(out.camera, path, "the");
  out.solve = ReadSolveRecord(root, path, out.camera);
  return out;
}

void WriteMrcalCameraModel(const std::string& path, const CameraModel& camera,
                           const Rigid3& cam_from_ref, bool force, const MrcalSolveRecord& solve) {
  io_internal::CheckCamera(camera, path, "the");
  WriteTextFileAtomic(path, io_internal::MrcalCameraModelText(camera, cam_from_ref, "", solve),
                      force);
}

// --- CALDIR ----------------------------------------------------------------------------------

namespace {

const char* kCalDirFiles[] = {"left.cameramodel", "right.cameramodel", "calibration.json",
                              "opencv.yml",       "ros/left.yaml",     "ros/right.yaml"};

bool IsEmptyDir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::directory_iterator(dir, ec) == fs::directory_iterator();
}

// Every file of the CALDIR as text, by its name in the folder. All texts come first, so a failure
// here (e.g. stereoRectify) leaves nothing on disk.
std::map<std::string, std::string> CalDirTexts(const std::string& dir_in, const Calibration& cal) {
  io_internal::CheckCamera(cal.rig.left, dir_in, "left");
  if (cal.has_right) io_internal::CheckCamera(cal.rig.right, dir_in, "right");
  std::map<std::string, std::string> files;
  files["left.cameramodel"] = io_internal::MrcalCameraModelText(
      cal.rig.left, Rigid3(), "left camera (cam0), the rig reference: extrinsics are identity",
      cal.mrcal_solve[0]);
  if (cal.has_right) {
    files["right.cameramodel"] = io_internal::MrcalCameraModelText(
        cal.rig.right, cal.rig.right_from_left,
        "right camera (cam1): extrinsics are rt_right_left (right_from_left, ref = left camera)",
        cal.mrcal_solve[1]);
  }
  files["calibration.json"] = CalibrationFileJson(cal).dump(2) + "\n";
  std::string ros_left, ros_right;
  try {
    files["opencv.yml"] = io_internal::OpenCvYamlText(cal);
    io_internal::RosCameraInfoTexts(cal, &ros_left, &ros_right);
  } catch (const InputError& e) {
    throw FileError(dir_in, e.what());
  }
  files["ros/left.yaml"] = ros_left;
  if (cal.has_right) files["ros/right.yaml"] = ros_right;
  return files;
}

// The files written into a fresh temporary sibling of `dir`; returns its path.
fs::path WriteTempCalDir(const std::string& dir_in, const fs::path& dir,
                         const std::map<std::string, std::string>& files) {
  std::error_code ec;
  if (!dir.parent_path().empty()) {
    fs::create_directories(dir.parent_path(), ec);
    if (ec) throw FileError(dir_in, "cannot create the parent folder: " + ec.message());
  }
  fs::path tmp = TempSiblingPath(dir);
  auto fail = [&](const std::string& what) {
    std::error_code ec2;
    fs::remove_all(tmp, ec2);
    throw FileError(dir_in, what);
  };
  fs::create_directories(tmp / "ros", ec);
  if (ec) fail("cannot create a temporary folder next to it: " + ec.message());
  for (const auto& [name, text] : files) {
    std::ofstream out(tmp / name, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) fail("cannot write " + name + " (disk full or no permission?)");
  }
  return tmp;
}

// --force on an existing folder: replace our files one by one and keep anything else the user
// put there (never delete a folder we did not create). Stale files of ours that the new
// calibration does not have (right.cameramodel of an old stereo calibration) are removed so
// the folder never mixes two calibrations.
void ReplaceCalDirFiles(const fs::path& tmp, const fs::path& dir,
                        const std::map<std::string, std::string>& files) {
  std::error_code ec;
  auto cleanup = [&] {
    std::error_code ec2;
    fs::remove_all(tmp, ec2);
  };
  fs::create_directories(dir / "ros", ec);
  for (const char* name : kCalDirFiles)
    if (!files.count(name)) fs::remove(dir / name, ec);
  for (const auto& [name, text] : files) {
    const fs::path target = dir / name;
    fs::rename(tmp / name, target, ec);
    if (ec) {
      cleanup();
      throw FileError(target.string(), "cannot replace: " + ec.message());
    }
  }
  cleanup();
}

}  // namespace

void WriteCalDir(const std::string& dir_in, const Calibration& cal, bool force,
                 const std::map<std::string, std::string>& extra_files) {
  const fs::path dir = NormalizedPath(dir_in);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw FileError(dir_in, "exists and is not a directory");
  }
  const bool existing = fs::exists(dir, ec) && !IsEmptyDir(dir);
  if (existing && !force) {
    throw OverwriteRefused(dir_in, ExistingOutput::kNonEmptyFolder);
  }
  std::map<std::string, std::string> files = CalDirTexts(dir_in, cal);
  files.insert(extra_files.begin(), extra_files.end());
  const fs::path tmp = WriteTempCalDir(dir_in, dir, files);
  if (existing) {
    ReplaceCalDirFiles(tmp, dir, files);
    return;
  }
  if (fs::exists(dir, ec)) fs::remove(dir, ec);  // an empty folder
  fs::rename(tmp, dir, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove_all(tmp, ec2);
    throw FileError(dir_in, "cannot rename the temporary folder into place: " + ec.message());
  }
}

Calibration ReadCalDir(const std::string& dir_in) {
  const fs::path dir = NormalizedPath(dir_in);
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw FileError(dir_in, "does not exist");
  if (!fs::is_directory(dir, ec))
    throw FileError(dir_in, "is not a directory (expected a calibration folder)");
  const fs::path left_path = dir / "left.cameramodel";
  if (!fs::exists(left_path, ec)) {
    throw FileError(dir_in, "not a calibration folder: left.cameramodel is missing");
  }
  Calibration cal;
  const MrcalCameraModel left = ReadMrcalCameraModel(left_path.string());
  cal.rig.left = left.camera;
  cal.mrcal_solve[0] = left.solve;
  const fs::path right_path = dir / "right.cameramodel";
  cal.has_right = fs::exists(right_path, ec);
  if (cal.has_right) {
    const MrcalCameraModel right = ReadMrcalCameraModel(right_path.string());
    cal.rig.right = right.camera;
    cal.mrcal_solve[1] = right.solve;
    // Both extrinsics are cam_from_ref; ours have ref = left, but a pair written by other tools
    // may share some other reference.
    cal.rig.right_from_left = right.cam_from_ref * left.cam_from_ref.Inverse();
  }
  const fs::path json_path = dir / "calibration.json";
  if (fs::exists(json_path, ec)) {
    const std::string text = io_internal::ReadTextFile(json_path.string());
    try {
      cal.info = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      throw FileError(json_path.string(), std::string("malformed JSON: ") + e.what());
    }
    if (!cal.info.is_object()) throw FileError(json_path.string(), "must hold a JSON object");
    try {
      ParseCalibrationInfo(cal.info);  // the shared keys' types, checked once for every reader
    } catch (const InputError& e) {
      throw FileError(json_path.string(), e.what());
    }
  }
  return cal;
}

// --- format detection --------------------------------------------------------------------------

CalFormat DetectCalFormat(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "does not exist");
  if (fs::is_directory(path, ec)) {
    if (fs::exists(fs::path(path) / "left.cameramodel", ec)) return CalFormat::kCalDir;
    if (fs::exists(fs::path(path) / "left.yaml", ec)) return CalFormat::kRos;
    throw FileError(path,
                    "is a directory without left.cameramodel (a calibration folder) or "
                    "left.yaml (ROS camera_info pair)");
  }
  const std::string text = io_internal::ReadTextFile(path);
  // First significant character: mrcal files are a Python dict.
  size_t i = 0;
  while (i < text.size()) {
    if (text[i] == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (std::isspace(static_cast<unsigned char>(text[i]))) {
      ++i;
    } else {
      break;
    }
  }
  if (text.compare(0, 9, "%YAML:1.0") == 0 || text.find("!!opencv-matrix") != std::string::npos) {
    return CalFormat::kOpenCv;
  }
  if (i < text.size() && text[i] == '{' && text.find("'lensmodel'") != std::string::npos) {
    return CalFormat::kMrcal;
  }
  auto has_key = [&](const std::string& key) {
    for (size_t p = text.find(key); p != std::string::npos; p = text.find(key, p + 1)) {
      const bool line_start = p == 0 || text[p - 1] == '\n' || text[p - 1] == ' ';
      if (line_start && p + key.size() < text.size() && text[p + key.size()] == ':') return true;
    }
    return false;
  };
  if (has_key("camera_matrix") && has_key("distortion_coefficients")) return CalFormat::kRos;
  if (has_key("cam0") && (has_key("intrinsics") || has_key("camera_model")))
    return CalFormat::kKalibr;
  if (i < text.size() && text[i] == '{')
    return CalFormat::kMrcal;  // let the reader say what is missing
  throw FileError(path,
                  "unknown calibration format (expected a mrcal .cameramodel, an OpenCV "
                  "%YAML:1.0 file, a ROS camera_info YAML, a Kalibr camchain or a "
                  "calibration folder)");
}

Calibration ReadAnyCalibration(const std::string& path) {
  switch (DetectCalFormat(path)) {
    case CalFormat::kCalDir:
      return ReadCalDir(path);
    case CalFormat::kMrcal: {
      Calibration cal;
      const MrcalCameraModel model = ReadMrcalCameraModel(path);
      cal.rig.left = model.camera;
      cal.mrcal_solve[0] = model.solve;
      cal.has_right = false;
      return cal;
    }
    case CalFormat::kOpenCv:
      return ReadOpenCvYaml(path);
    case CalFormat::kRos: {
      std::error_code ec;
      if (fs::is_directory(path, ec)) {
        const fs::path right = fs::path(path) / "right.yaml";
        const std::string left = (fs::path(path) / "left.yaml").string();
        if (fs::exists(right, ec)) return ReadRosStereoPair(left, right.string());
        Calibration cal;
        cal.rig.left = ReadRosCameraInfo(left);
        cal.has_right = false;
        return cal;
      }
      Calibration cal;
      cal.rig.left = ReadRosCameraInfo(path);
      cal.has_right = false;
      return cal;
    }
    case CalFormat::kKalibr:
      return ReadKalibrCamchain(path);
  }
  throw FileError(path, "unknown calibration format");
}

}  // namespace stereocal
