// `stereocal convert`: read any calibration format, write one (apps/cmd_convert.cc is the CLI).
//
// Output kind (--to, or from the output name when --to is empty):
//   caldir          a calibration folder with every format (default for a name without extension)
//   mrcal           NAME.cameramodel: one camera (a stereo input needs --camera left|right);
//                   a folder: left.cameramodel (+ right.cameramodel, extrinsics = right_from_left)
//   opencv          one file, *.yml / *.yaml (the default for those names)
//   ros             NAME.yaml: one camera (stereo needs --camera); a folder: left.yaml, right.yaml
#include <filesystem>

#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"

namespace stereocal {

namespace fs = std::filesystem;

void ConvertOptions::Check() const {
  if (in.empty()) throw InputError("convert: --in is required");
  if (out.empty()) throw InputError("convert: --out is required");
  if (!(to.empty() || to == "caldir" || to == "mrcal" || to == "opencv" || to == "ros")) {
    throw InputError("convert: --to must be caldir, mrcal, opencv or ros, not '" + to + "'");
  }
  if (!(camera.empty() || camera == "left" || camera == "right")) {
    throw InputError("convert: --camera must be left or right, not '" + camera + "'");
  }
  opencv.Check();
}

Calibration ReadAnyCalibration(const std::string& path, const OpenCvReadOptions& opencv) {
  if (DetectCalFormat(path) == CalFormat::kOpenCv) return ReadOpenCvYaml(path, opencv);
  return ReadAnyCalibration(path);
}

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
bool IsYamlName(const std::string& s) { return EndsWith(s, ".yml") || EndsWith(s, ".yaml"); }

Calibration SelectCamera(const Calibration& cal, const std::string& camera, const std::string& in) {
  if (camera.empty()) return cal;
  if (camera == "right" && !cal.has_right) {
    throw FileError(in, "has no right camera (--camera right)");
  }
  Calibration mono;
  mono.rig.left = camera == "right" ? cal.rig.right : cal.rig.left;
  // The record keeps the camera's icam_intrinsics, so it still points at the right camera's
  // intrinsics in the solve.
  mono.mrcal_solve[0] = cal.mrcal_solve[camera == "right" ? 1 : 0];
  mono.has_right = false;
  mono.info = cal.info;
  return mono;
}

void RequireSingle(const Calibration& cal, const ConvertOptions& o, const char* what) {
  if (cal.has_right && o.camera.empty()) {
    throw FileError(o.out, std::string("a ") + what +
                               " holds one camera but the input is a stereo pair: pass --camera "
                               "left|right, or give a folder name to write both");
  }
}

}  // namespace

std::vector<std::string> ConvertCalibration(const ConvertOptions& o) {
  o.Check();
  const Calibration input = ReadAnyCalibration(o.in, o.opencv);
  std::string to = o.to;
  if (to.empty()) {
    if (EndsWith(o.out, ".cameramodel")) {
      to = "mrcal";
    } else if (IsYamlName(o.out)) {
      to = "opencv";
    } else if (fs::path(o.out).has_extension() && !fs::is_directory(o.out)) {
      throw FileError(o.out,
                      "cannot tell the output format from the name; pass --to "
                      "caldir|mrcal|opencv|ros");
    } else {
      to = "caldir";
    }
  }
  // A left/right choice keeps the right camera's own parameters; in a stereo .cameramodel the
  // right camera's extrinsics are right_from_left.
  const Rigid3 right_from_left = input.rig.right_from_left;
  const Calibration cal = SelectCamera(input, o.camera, o.in);
  std::vector<std::string> written;

  if (to == "caldir") {
    WriteCalDir(o.out, cal, o.force);
    written.push_back(o.out);
  } else if (to == "mrcal") {
    if (EndsWith(o.out, ".cameramodel")) {
      RequireSingle(cal, o, ".cameramodel");
      const Rigid3 cam_from_ref = o.camera == "right" ? right_from_left : Rigid3();
      WriteMrcalCameraModel(o.out, cal.rig.left, cam_from_ref, o.force, cal.mrcal_solve[0]);
      written.push_back(o.out);
    } else {
      const std::string left = (fs::path(o.out) / "left.cameramodel").string();
      const std::string right = (fs::path(o.out) / "right.cameramodel").string();
      CheckOverwrite(left, o.force);
      if (cal.has_right) CheckOverwrite(right, o.force);
      WriteMrcalCameraModel(left, cal.rig.left, Rigid3(), o.force, cal.mrcal_solve[0]);
      written.push_back(left);
      if (cal.has_right) {
        WriteMrcalCameraModel(right, cal.rig.right, cal.rig.right_from_left, o.force,
                              cal.mrcal_solve[1]);
        written.push_back(right);
      }
    }
  } else if (to == "opencv") {
    if (fs::is_directory(o.out))
      throw FileError(o.out, "is a directory; --to opencv writes one file");
    WriteOpenCvYaml(o.out, cal, o.force);
    written.push_back(o.out);
  } else if (to == "ros") {
    if (IsYamlName(o.out)) {
      RequireSingle(cal, o, "camera_info file");
      WriteRosCameraInfo(o.out, "", cal, o.force);
      written.push_back(o.out);
    } else {
      const std::string left = (fs::path(o.out) / "left.yaml").string();
      const std::string right = (fs::path(o.out) / "right.yaml").string();
      WriteRosCameraInfo(left, cal.has_right ? right : "", cal, o.force);
      written.push_back(left);
      if (cal.has_right) written.push_back(right);
    }
  }
  return written;
}

}  // namespace stereocal
