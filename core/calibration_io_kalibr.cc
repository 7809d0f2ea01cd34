// Kalibr camchain YAML (read only), through core's strict YAML reader: cam0 / cam1 with
// camera_model pinhole, intrinsics [fu fv pu pv], distortion_model radtan (k1 k2 r1 r2 = OpenCV's
// k1 k2 p1 p2) or none, resolution [w h], and on cam1 T_cn_cnm1, the 4x4 transform from cam0 to
// cam1 coordinates (right_from_left).
#include <Eigen/Core>
#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/calibration_io_internal.h"
#include "core/error.h"
#include "core/yaml_reader.h"

namespace stereocal {

using io_internal::CameraFromK;
using io_internal::LoadYaml;
using io_internal::NumberSeq;
using io_internal::Require;

namespace {

// Kalibr's camchain keys of one camera (camchain-imucam files add the IMU ones).
const std::initializer_list<const char*> kKalibrCameraKeys = {
    "camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "rostopic",
    "cam_overlaps", "T_cn_cnm1",  "T_cam_imu",        "timeshift_cam_imu", "line_delay"};

CameraModel ReadKalibrCamera(const YamlNode& cam) {
  cam.ExpectMap(kKalibrCameraKeys);
  const YamlNode model_node = Require(cam, "camera_model");
  const std::string model = model_node.String();
  if (model != "pinhole")
    model_node.Fail("unsupported camera_model '" + model + "' (stereocal reads pinhole)");
  const std::vector<double> k = NumberSeq(Require(cam, "intrinsics"));
  if (k.size() != 4) cam["intrinsics"].Fail("must be [fu, fv, pu, pv]");
  const YamlNode dmodel_node = Require(cam, "distortion_model");
  const std::string dmodel = dmodel_node.String();
  std::vector<double> d;
  if (dmodel == "radtan") {
    d = NumberSeq(Require(cam, "distortion_coeffs"));
    if (d.size() != 4)
      cam["distortion_coeffs"].Fail("(radtan) must have 4 values [k1, k2, r1, r2]");
  } else if (dmodel != "none") {
    dmodel_node.Fail("unsupported distortion_model '" + dmodel +
                     "' (stereocal reads radtan and none; equidistant/fov are other lens "
                     "families)");
  }
  const std::vector<double> res = NumberSeq(Require(cam, "resolution"));
  if (res.size() != 2 || res[0] < 1 || res[1] < 1 || res[0] != std::floor(res[0]) ||
      res[1] != std::floor(res[1])) {
    cam["resolution"].Fail("must be [width, height] positive integers");
  }
  Eigen::MatrixXd K = Eigen::Matrix3d::Identity();
  K(0, 0) = k[0];
  K(1, 1) = k[1];
  K(0, 2) = k[2];
  K(1, 2) = k[3];
  return CameraFromK(K, d, static_cast<int>(res[0]), static_cast<int>(res[1]), cam.file(),
                     cam.Sub("intrinsics"));
}

// cam1's T_cn_cnm1: right_from_left as a 4x4 transform.
Rigid3 ReadKalibrTransform(const YamlNode& cam1) {
  const YamlNode T = Require(cam1, "T_cn_cnm1");
  if (T.SeqSize() != 4) T.Fail("must be a 4x4 matrix");
  Eigen::Matrix4d m;
  for (size_t r = 0; r < 4; ++r) {
    const std::vector<double> row = NumberSeq(T.At(r));
    if (row.size() != 4) T.At(r).Fail("must be a row of 4 numbers (a 4x4 matrix)");
    for (int c = 0; c < 4; ++c) m(static_cast<int>(r), c) = row[c];
  }
  if (m(3, 3) != 1.0 || m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0)
    T.Fail("last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R =
      io_internal::NearestRotation(m.topLeftCorner<3, 3>(), T.file(), "cam1.T_cn_cnm1");
  return Rigid3(R, Eigen::Vector3d(m.topRightCorner<3, 1>()));
}

}  // namespace

Calibration ReadKalibrCamchain(const std::string& path) {
  const YamlNode root = LoadYaml(path);
  // camN keys only; cameras after cam1 are not part of the stereo pair and are ignored.
  for (const auto& kv : root.raw()) {
    const std::string key = kv.first.Scalar();
    const bool camera = key.size() > 3 && key.compare(0, 3, "cam") == 0 &&
                        key.find_first_not_of("0123456789", 3) == std::string::npos;
    if (!camera) YamlNode(kv.second, path, key).Fail("unknown key (allowed here: cam0, cam1, ...)");
  }
  Calibration cal;
  cal.rig.left = ReadKalibrCamera(Require(root, "cam0"));
  cal.has_right = root.Has("cam1");
  if (!cal.has_right) return cal;
  const YamlNode cam1 = root["cam1"];
  cal.rig.right = ReadKalibrCamera(cam1);
  cal.rig.right_from_left = ReadKalibrTransform(cam1);
  return cal;
}

}  // namespace stereocal
