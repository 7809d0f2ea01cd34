// KITTI's per-frame files: timestamps.txt, OXTS packets, Velodyne scans, and the conversions of
// each into the suite's conventions (docs/kitti.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/kitti.h"
#include "core/session.h"

namespace stereocal::kitti {

namespace {

constexpr double kPi = 3.14159265358979323846;
// OXTS reports the horizontal position accuracy only; GNSS heights are typically 1.5 times worse
// than the horizontal position (VDOP against HDOP).
constexpr double kVerticalToHorizontalAccuracy = 1.5;
// Velodyne returns nearer than this along the camera axis are the car itself or noise.
constexpr double kMinDepthM = 0.5;
// The heading of the track is noise when the car is nearly standing.
constexpr double kMinSpeedForHeadingMps = 1.0;
const char* const kOxtsNames[OxtsPacket::kValues] = {
    "lat",          "lon",     "alt",     "roll",    "pitch",   "yaw",    "vn", "ve",
    "vf",           "vl",      "vu",      "ax",      "ay",      "az",     "af", "al",
    "au",           "wx",      "wy",      "wz",      "wf",      "wl",     "wu", "pos_accuracy",
    "vel_accuracy", "navstat", "numsats", "posmode", "velmode", "orimode"};

// "13" -> 13 when all digits, else -1.
long Digits(const std::string& s) {
  if (s.empty() || !std::all_of(s.begin(), s.end(), ::isdigit)) return -1;
  return std::strtol(s.c_str(), nullptr, 10);
}

}  // namespace

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

int64_t ParseTimestamp(const std::string& text, const std::string& where) {
  // "YYYY-MM-DD hh:mm:ss.fffffffff": fixed positions; the fraction has 1 to 9 digits.
  auto bad = [&]() -> InputError {
    return InputError(where + ": '" + text + "' is not a KITTI time (YYYY-MM-DD hh:mm:ss.fff)");
  };
  if (text.size() < 21 || text[4] != '-' || text[7] != '-' || text[10] != ' ' || text[13] != ':' ||
      text[16] != ':' || text[19] != '.' || text.size() > 29)
    throw bad();
  std::tm tm{};
  tm.tm_year = static_cast<int>(Digits(text.substr(0, 4))) - 1900;
  tm.tm_mon = static_cast<int>(Digits(text.substr(5, 2))) - 1;
  tm.tm_mday = static_cast<int>(Digits(text.substr(8, 2)));
  tm.tm_hour = static_cast<int>(Digits(text.substr(11, 2)));
  tm.tm_min = static_cast<int>(Digits(text.substr(14, 2)));
  tm.tm_sec = static_cast<int>(Digits(text.substr(17, 2)));
  const std::string fraction = text.substr(20);
  const long fraction_value = Digits(fraction);
  if (tm.tm_year < 0 || tm.tm_mon < 0 || tm.tm_mon > 11 || tm.tm_mday < 1 || tm.tm_mday > 31 ||
      tm.tm_hour < 0 || tm.tm_hour > 23 || tm.tm_min < 0 || tm.tm_min > 59 || tm.tm_sec < 0 ||
      tm.tm_sec > 60 || fraction_value < 0)
    throw bad();
  int64_t fraction_ns = fraction_value;
  for (size_t i = fraction.size(); i < 9; ++i) fraction_ns *= 10;
  // timegm: the broken-down time as UTC; the local offset is taken off afterwards.
  const int64_t seconds = static_cast<int64_t>(timegm(&tm)) - kUtcOffsetS;
  return seconds * 1'000'000'000 + fraction_ns;
}

std::vector<int64_t> ReadTimestamps(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open (every KITTI stream has a timestamps.txt)");
  std::vector<int64_t> times;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    times.push_back(ParseTimestamp(line, path + ":" + std::to_string(number)));
  }
  if (times.empty()) throw FileError(path, "lists no timestamps");
  return times;
}

OxtsPacket ReadOxtsPacket(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "missing OXTS packet (cannot open)");
  OxtsPacket p;
  std::string token;
  int n = 0;
  while (in >> token) {
    if (n == OxtsPacket::kValues)
      throw FileError(path, "more than " + std::to_string(OxtsPacket::kValues) + " values");
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) {
      throw FileError(path, "value " + std::to_string(n + 1) + " (" + kOxtsNames[n] + "): '" +
                                token + "' is not a finite number");
    }
    p.v[n++] = v;
  }
  if (n != OxtsPacket::kValues) {
    throw FileError(path, std::to_string(n) + " values, an OXTS packet has " +
                              std::to_string(OxtsPacket::kValues) + " (oxts/dataformat.txt)");
  }
  return p;
}

NavSample NavSampleFromOxts(const OxtsPacket& packet, int64_t t_ns) {
  // OXTS: enu_from_imu = Rz(yaw) Ry(pitch) Rx(roll) (KITTI devkit convertOxtsToPose).
  const Eigen::Matrix3d enu_from_imu =
      Rigid3::FromRollPitchYaw(packet.roll(), packet.pitch(), packet.yaw()).RotationMatrix();
  Eigen::Matrix3d ned_from_enu;
  ned_from_enu << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Eigen::Matrix3d imu_from_body = BodyFromImu().RotationMatrix().transpose();
  const Rigid3 nav_from_body(ned_from_enu * enu_from_imu * imu_from_body, Eigen::Vector3d::Zero());
  const Eigen::Vector3d rpy = nav_from_body.RollPitchYaw();
  NavSample s;
  s.t_ns = t_ns;
  s.lat_deg = packet.lat();
  s.lon_deg = packet.lon();
  s.alt_m = packet.alt();
  s.roll = rpy.x();
  s.pitch = rpy.y();
  s.yaw = rpy.z();
  s.std_north = s.std_east = packet.pos_accuracy();
  s.std_down = kVerticalToHorizontalAccuracy * packet.pos_accuracy();
  return s;
}

std::vector<Eigen::Vector3d> ReadVelodyneScan(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "missing Velodyne scan (cannot open)");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr size_t kPointBytes = 4 * sizeof(float);
  if (bytes.size() % kPointBytes != 0) {
    throw FileError(path, std::to_string(bytes.size()) +
                              " bytes is not a whole number of points (x, y, z, reflectance as "
                              "float32, 16 bytes each)");
  }
  std::vector<Eigen::Vector3d> points(bytes.size() / kPointBytes);
  for (size_t i = 0; i < points.size(); ++i) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + i * kPointBytes, sizeof(xyz));
    points[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    if (!points[i].allFinite())
      throw FileError(path, "point " + std::to_string(i) + " is not finite");
  }
  return points;
}

std::vector<Eigen::Vector3d> ReadVelodyneTextScan(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "missing Velodyne scan (cannot open)");
  std::vector<Eigen::Vector3d> points;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const char* p = line.c_str();
    double v[4];
    int n = 0;
    for (char* end = nullptr; n < 4; ++n, p = end) {
      v[n] = std::strtod(p, &end);
      if (end == p || !std::isfinite(v[n])) break;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (n == 0 && *p == '\0') continue;  // an empty line
    if (n != 4 || *p != '\0') {
      throw FileError(path + ":" + std::to_string(number),
                      "'" + line + "' is not 'x y z reflectance' (4 finite numbers)");
    }
    points.emplace_back(v[0], v[1], v[2]);
  }
  return points;
}

std::vector<Eigen::Vector3d> ReadVelodyneFile(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".bin") return ReadVelodyneScan(path);
  if (ext == ".txt") return ReadVelodyneTextScan(path);
  throw FileError(path, "a Velodyne scan is a .bin (float32) or .txt (text) file");
}

std::vector<uint16_t> DepthImage(const std::vector<Eigen::Vector3d>& points_velo,
                                 const Rigid3& left_from_velo, const CameraModel& left) {
  const int w = left.width, h = left.height;
  std::vector<uint16_t> image(static_cast<size_t>(w) * h, 0);
  const double max_depth_m = 65535.0 / kLidarDepthScale;
  for (const Eigen::Vector3d& p : points_velo) {
    const Eigen::Vector3d x = left_from_velo * p;
    if (!(x.z() >= kMinDepthM && x.z() <= max_depth_m)) continue;
    // Pixel centres at integer coordinates (docs/conventions.md): the nearest pixel.
    const long u = std::lround(left.fx() * x.x() / x.z() + left.cx());
    const long v = std::lround(left.fy() * x.y() / x.z() + left.cy());
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    const auto value = static_cast<uint16_t>(std::lround(x.z() * kLidarDepthScale));
    uint16_t& pixel = image[static_cast<size_t>(v) * w + u];
    if (value > 0 && (pixel == 0 || value < pixel)) pixel = value;
  }
  return image;
}

NavCheck CheckNav(const std::vector<NavSample>& nav, const std::vector<OxtsPacket>& packets) {
  NavCheck c;
  if (nav.size() < 3) return c;
  const NavTrack track(nav);
  std::vector<double> velocity, heading, level;
  for (size_t i = 1; i + 1 < nav.size(); ++i) {
    const double dt = 1e-9 * static_cast<double>(nav[i + 1].t_ns - nav[i - 1].t_ns);
    const Eigen::Vector3d v_ned =
        (track.PositionNed(nav[i + 1].t_ns) - track.PositionNed(nav[i - 1].t_ns)) / dt;
    const Eigen::Vector3d neu = packets[i].VelocityNeu(), flu = packets[i].VelocityFlu();
    velocity.push_back((v_ned - Eigen::Vector3d(neu.x(), neu.y(), -neu.z())).norm());
    const Eigen::Matrix3d heading_frame =
        Eigen::AngleAxisd(nav[i].yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    level.push_back(
        (heading_frame.transpose() * v_ned - Eigen::Vector3d(flu.x(), -flu.y(), -flu.z())).norm());
    if (v_ned.head<2>().norm() > kMinSpeedForHeadingMps) {
      const double d = std::atan2(v_ned.y(), v_ned.x()) - nav[i].yaw;
      heading.push_back(std::abs(std::remainder(d, 2 * kPi)) * 180.0 / kPi);
    }
  }
  c.velocity_vs_track_mps = Median(velocity);
  c.heading_vs_track_deg = Median(heading);
  c.level_velocity_vs_flu_mps = Median(level);
  c.samples = static_cast<int>(velocity.size());
  return c;
}

}  // namespace stereocal::kitti
