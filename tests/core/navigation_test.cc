// Geodesy (against CartConvert and closed-form WGS84 formulas), nav/target CSV files,
// interpolation.
#include "core/navigation.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::ExpectInputError;
using stereocal::test::TempDir;
using stereocal::test::WriteFile;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// WGS84 (NIMA TR8350.2): a = 6378137 m, f = 1/298.257223563.
constexpr double kA = 6378137.0;
constexpr double kF = 1.0 / 298.257223563;
constexpr double kE2 = kF * (2.0 - kF);

// Geodetic -> ECEF, the closed form (TR8350.2 eq. 4-14), written out here independently of
// GeographicLib.
Eigen::Vector3d EcefFromGeodetic(double lat_deg, double lon_deg, double h) {
  const double phi = lat_deg * kDeg, lam = lon_deg * kDeg;
  const double n = kA / std::sqrt(1.0 - kE2 * std::sin(phi) * std::sin(phi));
  return {(n + h) * std::cos(phi) * std::cos(lam), (n + h) * std::cos(phi) * std::sin(lam),
          (n * (1.0 - kE2) + h) * std::sin(phi)};
}

// NED of a point relative to a reference: ECEF difference rotated into the reference's tangent
// plane.
Eigen::Vector3d NedByFormula(double lat0, double lon0, double h0, double lat, double lon,
                             double h) {
  const Eigen::Vector3d d = EcefFromGeodetic(lat, lon, h) - EcefFromGeodetic(lat0, lon0, h0);
  const double sp = std::sin(lat0 * kDeg), cp = std::cos(lat0 * kDeg);
  const double sl = std::sin(lon0 * kDeg), cl = std::cos(lon0 * kDeg);
  const double east = -sl * d.x() + cl * d.y();
  const double north = -sp * cl * d.x() - sp * sl * d.y() + cp * d.z();
  const double up = cp * cl * d.x() + cp * sl * d.y() + sp * d.z();
  return {north, east, -up};
}

const char* kNavHeader =
    "#timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],std_north [m],"
    "std_east [m],std_down [m]\n";

std::string NavLine(int64_t t, double lat = 63.43, double lon = 10.39, double yaw = 0.1) {
  std::ostringstream o;
  o.precision(17);
  o << t << "," << lat << "," << lon << ",1.5,0.01,-0.02," << yaw << ",0.02,0.02,0.05\n";
  return o.str();
}

Eigen::Matrix3d Rz(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}
Eigen::Matrix3d Rx(double a) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}

}  // namespace

TEST_CASE("LocalNed agrees with GeographicLib's CartConvert tool", "[unit][core][nav]") {
  // Reference near Trondheim harbour; points from a few metres to ~10 km and 1 km up.
  const double lat0 = 63.4305, lon0 = 10.3951, h0 = 12.0;
  const std::vector<std::array<double, 3>> points = {
      {63.4305, 10.3951, 12.0},  {63.4306, 10.3952, 13.0}, {63.4400, 10.4000, 0.0},
      {63.5200, 10.3951, 12.0},  {63.4305, 10.5950, 12.0}, {63.3500, 10.2500, -20.0},
      {63.4800, 10.5000, 1000.0}};
  TempDir tmp("geo");
  std::ostringstream in;
  in.precision(12);
  for (const auto& p : points) in << p[0] << " " << p[1] << " " << p[2] << "\n";
  WriteFile(tmp / "points.txt", in.str());
  std::ostringstream cmd;
  cmd.precision(12);
  cmd << "CartConvert -l " << lat0 << " " << lon0 << " " << h0 << " -p 9 < "
      << (tmp / "points.txt");
  const auto result = test::Run(cmd.str());
  INFO("CartConvert (Debian package geographiclib-tools) output: " << result.output);
  REQUIRE(result.exit_code == 0);
  std::istringstream out(result.output);
  const LocalNed frame(lat0, lon0, h0);
  double max_dist = 0;
  for (const auto& p : points) {
    double east = 0, north = 0, up = 0;
    REQUIRE(static_cast<bool>(out >> east >> north >> up));
    const Eigen::Vector3d ned = frame.FromGeodetic(p[0], p[1], p[2]);
    CHECK(ned.x() == Approx(north).margin(1e-6));
    CHECK(ned.y() == Approx(east).margin(1e-6));
    CHECK(ned.z() == Approx(-up).margin(1e-6));
    max_dist = std::max(max_dist, ned.head<2>().norm());
  }
  CHECK(max_dist > 9000.0);  // the set really reaches ~10 km
}

TEST_CASE("LocalNed agrees with the closed-form WGS84 ECEF formula", "[unit][core][nav]") {
  // Reference at lat 0, lon 0, h 0: ENU axes are ECEF Y, Z, X - a, so NED = (Z, Y, a - X).
  {
    const LocalNed frame(0.0, 0.0, 0.0);
    const Eigen::Vector3d ecef = EcefFromGeodetic(0.05, 0.08, 30.0);
    const Eigen::Vector3d ned = frame.FromGeodetic(0.05, 0.08, 30.0);
    CHECK(ned.x() == Approx(ecef.z()).margin(1e-6));
    CHECK(ned.y() == Approx(ecef.y()).margin(1e-6));
    CHECK(ned.z() == Approx(kA - ecef.x()).margin(1e-6));
  }
  // Published value: the equator / prime meridian point at h = 0 is (a, 0, 0) in ECEF, i.e.
  // 6378137 m from the centre; the north pole is b = a (1 - f) = 6356752.314245 m up the Z axis.
  {
    const LocalNed frame(0.0, 0.0, 0.0);
    const Eigen::Vector3d ned = frame.FromGeodetic(90.0, 0.0, 0.0);
    CHECK(ned.x() == Approx(6356752.314245).margin(1e-5));
    CHECK(ned.z() == Approx(kA).margin(1e-5));
  }
  // General reference: against ECEF differences rotated to the tangent plane.
  const double lat0 = 63.4305, lon0 = 10.3951, h0 = 12.0;
  const LocalNed frame(lat0, lon0, h0);
  for (const auto& p : std::vector<std::array<double, 3>>{
           {63.52, 10.3951, 12.0}, {63.4305, 10.595, 40.0}, {63.35, 10.25, -20.0}}) {
    const Eigen::Vector3d expected = NedByFormula(lat0, lon0, h0, p[0], p[1], p[2]);
    CHECK((frame.FromGeodetic(p[0], p[1], p[2]) - expected).norm() < 1e-6);
  }
  // Straight up is straight "down = -h".
  CHECK((frame.FromGeodetic(lat0, lon0, h0 + 100.0) - Eigen::Vector3d(0, 0, -100.0)).norm() < 1e-9);
  // A small step north equals the meridian arc M(phi) * dphi, M = a (1 - e^2) / (1 - e^2
  // sin^2)^1.5.
  const double dlat = 1e-5;
  const double s = std::sin(lat0 * kDeg);
  const double meridian_radius = kA * (1.0 - kE2) / std::pow(1.0 - kE2 * s * s, 1.5);
  const double h_factor = 1.0 + h0 / meridian_radius;  // the arc at height h0
  const Eigen::Vector3d north = frame.FromGeodetic(lat0 + dlat, lon0, h0);
  CHECK(north.x() == Approx(meridian_radius * h_factor * dlat * kDeg).margin(1e-6));
  CHECK(std::abs(north.y()) < 1e-9);
}

TEST_CASE("LocalNed geodetic -> NED -> geodetic round trip", "[unit][core][nav]") {
  const LocalNed frame(-33.8568, 151.2153, 5.0);  // a southern / eastern reference too
  for (const Eigen::Vector3d& ned :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1234.5, -876.25, 3.0),
        Eigen::Vector3d(-9000, 7000, -150), Eigen::Vector3d(10, 10000, 20)}) {
    double lat = 0, lon = 0, alt = 0;
    frame.ToGeodetic(ned, &lat, &lon, &alt);
    CHECK((frame.FromGeodetic(lat, lon, alt) - ned).norm() < 1e-6);
    double lat2 = 0, lon2 = 0, alt2 = 0;
    frame.ToGeodetic(frame.FromGeodetic(lat, lon, alt), &lat2, &lon2, &alt2);
    CHECK(std::abs(lat2 - lat) < 1e-9);
    CHECK(std::abs(lon2 - lon) < 1e-9);
    CHECK(std::abs(alt2 - alt) < 1e-6);
  }
  // Copies are independent and equal.
  LocalNed copy = frame;
  copy = LocalNed(10, 10, 0);
  const LocalNed copy2(frame);
  CHECK(copy2.lat0() == frame.lat0());
  CHECK((copy2.FromGeodetic(-33.85, 151.22, 0) - frame.FromGeodetic(-33.85, 151.22, 0)).norm() ==
        0);
}

TEST_CASE("NavTrack interpolates positions linearly in NED and attitude by SLERP",
          "[unit][core][nav]") {
  const LocalNed frame(63.43, 10.39, 0.0);
  double lat1 = 0, lon1 = 0, alt1 = 0;
  frame.ToGeodetic(Eigen::Vector3d(100.0, 50.0, -2.0), &lat1, &lon1, &alt1);
  std::vector<NavSample> samples(2);
  samples[0].t_ns = 1'000'000'000;
  samples[0].lat_deg = 63.43;
  samples[0].lon_deg = 10.39;
  samples[0].yaw = 1.0;
  samples[1].t_ns = 11'000'000'000;
  samples[1].lat_deg = lat1;
  samples[1].lon_deg = lon1;
  samples[1].alt_m = alt1;
  samples[1].roll = 0.4;
  samples[1].yaw = 1.0;
  const NavTrack track(samples, "mem.csv");
  // Quarter way: p = (25, 12.5, -0.5); roll 0.1 about the same body x axis (the relative rotation
  // has a fixed axis, so SLERP is exactly Rz(1.0) Rx(0.1)).
  const int64_t t = 3'500'000'000;
  CHECK((track.PositionNed(t) - Eigen::Vector3d(25.0, 12.5, -0.5)).norm() < 1e-6);
  const Rigid3 nav_from_body = track.NavFromBody(t);
  CHECK((nav_from_body.translation - Eigen::Vector3d(25.0, 12.5, -0.5)).norm() < 1e-6);
  CHECK((nav_from_body.RotationMatrix() - Rz(1.0) * Rx(0.1)).norm() < 1e-12);
  // At the samples themselves: exact.
  CHECK(track.NavFromBody(samples[0].t_ns).translation.norm() < 1e-9);
  CHECK((track.NavFromBody(samples[1].t_ns).RotationMatrix() - Rz(1.0) * Rx(0.4)).norm() < 1e-12);
  CHECK(track.Covers(samples[1].t_ns));
  CHECK(!track.Covers(samples[1].t_ns + 1));

  SECTION("pure yaw 0 -> 90 deg: a quarter of the way is 22.5 deg") {
    std::vector<NavSample> s = samples;
    s[0].yaw = 0.0;
    s[1].yaw = kPi / 2;
    s[1].roll = 0.0;
    const NavTrack yaw_track(s);
    CHECK((yaw_track.NavFromBody(3'500'000'000).RotationMatrix() - Rz(22.5 * kDeg)).norm() < 1e-12);
  }
  SECTION("yaw 359 -> 1 deg takes the short way through 0") {
    std::vector<NavSample> s = samples;
    s[0].yaw = 359.0 * kDeg;
    s[1].yaw = 1.0 * kDeg;
    s[1].roll = 0.0;
    const NavTrack wrap(s);
    CHECK((wrap.NavFromBody(6'000'000'000).RotationMatrix() - Eigen::Matrix3d::Identity()).norm() <
          1e-12);
    CHECK((wrap.NavFromBody(3'500'000'000).RotationMatrix() - Rz(-0.5 * kDeg)).norm() < 1e-12);
  }
  SECTION("a query outside the covered time names the source and the times") {
    ExpectInputError([&] { track.NavFromBody(500'000'000); },
                     {"mem.csv", "500000000 ns", "1000000000 ns", "11000000000 ns", "outside"});
    ExpectInputError([&] { track.PositionNed(11'000'000'001); }, {"mem.csv", "11000000001"});
  }
  SECTION("SetFrame re-expresses positions in another local frame") {
    NavTrack moved = track;
    const LocalNed other(63.43, 10.38, 0.0);
    moved.SetFrame(other);
    CHECK((moved.PositionNed(samples[0].t_ns) - other.FromGeodetic(63.43, 10.39, 0.0)).norm() <
          1e-9);
  }
}

TEST_CASE("NavTrack Save/Load round trip is bit exact, CRLF and blank lines tolerated",
          "[unit][core][nav]") {
  TempDir tmp("nav");
  std::vector<NavSample> samples;
  for (int i = 0; i < 5; ++i) {
    NavSample s;
    s.t_ns = 1'700'000'000'000'000'000LL + i * 100'000'000LL;
    s.lat_deg = 63.4305123456789 + i * 1.234567e-6;
    s.lon_deg = 10.3951987654321 - i * 2.5e-6;
    s.alt_m = 0.1 * i + 1.0 / 3.0;
    s.roll = 0.01 * i;
    s.pitch = -0.003;
    s.yaw = 3.1 + 0.01 * i;
    s.std_north = 0.02;
    s.std_east = 0.021;
    s.std_down = 0.05;
    samples.push_back(s);
  }
  const std::string path = tmp / "nav0/data.csv";
  NavTrack::Save(path, samples, false);
  const NavTrack loaded = NavTrack::Load(path);
  REQUIRE(loaded.samples().size() == samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const NavSample& a = samples[i];
    const NavSample& b = loaded.samples()[i];
    CHECK(a.t_ns == b.t_ns);
    CHECK(a.lat_deg == b.lat_deg);
    CHECK(a.lon_deg == b.lon_deg);
    CHECK(a.alt_m == b.alt_m);
    CHECK(a.roll == b.roll);
    CHECK(a.pitch == b.pitch);
    CHECK(a.yaw == b.yaw);
    CHECK(a.std_north == b.std_north);
    CHECK(a.std_east == b.std_east);
    CHECK(a.std_down == b.std_down);
  }
  // The written header is the documented one.
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  CHECK(header + "\n" == kNavHeader);
  // No overwrite without force.
  ExpectInputError([&] { NavTrack::Save(path, samples, false); }, {path, "exists"});
  NavTrack::Save(path, samples, true);

  // CRLF line ends, spaces and trailing blank lines.
  const std::string crlf = tmp / "crlf.csv";
  WriteFile(
      crlf,
      std::string("#timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],"
                  "std_north [m],std_east [m],std_down [m]\r\n") +
          "100, 63.43, 10.39, 1.0, 0, 0, 0.5, 0.1, 0.1, 0.1\r\n"
          "200,63.4301,10.39,1.0,0,0,0.5,0.1,0.1,0.1\r\n\r\n\n");
  const NavTrack t = NavTrack::Load(crlf);
  REQUIRE(t.samples().size() == 2);
  CHECK(t.samples()[0].lat_deg == 63.43);
  CHECK(t.samples()[1].t_ns == 200);
}

TEST_CASE("NavTrack::Load rejects bad files with file:line and the problem", "[unit][core][nav]") {
  TempDir tmp("navbad");
  const std::string p = tmp / "data.csv";
  SECTION("missing file") {
    ExpectInputError([&] { NavTrack::Load(tmp / "nope.csv"); }, {"nope.csv", "does not exist"});
  }
  SECTION("NaN") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) +
                     "200,63.43,nan,1.5,0.01,-0.02,0.1,0.02,0.02,0.05\n" + NavLine(300));
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "lon [deg]", "nan", "finite"});
  }
  SECTION("inf") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) +
                     "200,63.43,10.39,inf,0.01,-0.02,0.1,0.02,0.02,0.05\n");
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "alt [m]", "finite"});
  }
  SECTION("non-numeric") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) +
                     "200,63.43,10.39,1.5,abc,-0.02,0.1,0.02,0.02,0.05\n");
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "roll [rad]", "'abc' is not a number"});
  }
  SECTION("non-numeric timestamp") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + "2.5e3,63.43,10.39,1.5,0,0,0,0,0,0\n");
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "timestamp", "not an integer"});
  }
  SECTION("non-monotonic timestamps") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + NavLine(300) + NavLine(200));
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":4", "200", "300", "strictly increasing"});
  }
  SECTION("duplicate timestamps") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + NavLine(100));
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "strictly increasing"});
  }
  SECTION("wrong column count") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + "200,63.43,10.39,1.5,0,0,0,0,0\n");
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "expected 10", "found 9"});
  }
  SECTION("fewer than 2 samples") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100));
    ExpectInputError([&] { NavTrack::Load(p); }, {p, "1 sample", "at least 2"});
    WriteFile(p, kNavHeader);
    ExpectInputError([&] { NavTrack::Load(p); }, {p, "0 sample"});
  }
  SECTION("latitude out of range") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + NavLine(200, 95.0));
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "latitude"});
  }
  SECTION("negative standard deviation") {
    WriteFile(p, std::string(kNavHeader) + NavLine(100) + "200,63.43,10.39,1.5,0,0,0,-1,0,0\n");
    ExpectInputError([&] { NavTrack::Load(p); }, {p + ":3", "standard deviations"});
  }
  SECTION("Save refuses invalid samples") {
    std::vector<NavSample> s(2);
    s[0].t_ns = 5;
    s[1].t_ns = 5;
    ExpectInputError([&] { NavTrack::Save(p, s, true); }, {p, "strictly increasing"});
  }
}

TEST_CASE("TargetTrack: load, interpolate in NED, errors", "[unit][core][nav]") {
  TempDir tmp("target");
  const LocalNed frame(63.43, 10.39, 0.0);
  double lat = 0, lon = 0, alt = 0;
  frame.ToGeodetic(Eigen::Vector3d(200.0, -40.0, 0.0), &lat, &lon, &alt);
  std::vector<TargetSample> samples(2);
  samples[0] = {0, 63.43, 10.39, 0.0, 0.03, 0.06};
  samples[1] = {2'000'000'000, lat, lon, alt, 0.03, 0.06};
  const std::string path = tmp / "target0/data.csv";
  TargetTrack::Save(path, samples, false);
  const TargetTrack track = TargetTrack::Load(path);
  REQUIRE(track.samples().size() == 2);
  CHECK(track.samples()[1].lat_deg == lat);
  CHECK((track.PositionNed(frame, 500'000'000) - Eigen::Vector3d(50.0, -10.0, 0.0)).norm() < 1e-6);
  CHECK(track.Covers(0));
  CHECK(!track.Covers(-1));
  ExpectInputError([&] { track.PositionNed(frame, 3'000'000'000); },
                   {path, "3000000000 ns", "outside"});

  const std::string bad = tmp / "bad.csv";
  WriteFile(
      bad,
      "#timestamp [ns],lat [deg],lon [deg],alt [m],std_h [m],std_v [m]\n0,63.43,10.39,0,0.03\n");
  ExpectInputError([&] { TargetTrack::Load(bad); }, {bad + ":2", "expected 6", "found 5"});
  WriteFile(bad, "0,63.43,10.39,0,0.03,0.05\n0,63.43,10.39,0,0.03,0.05\n");
  ExpectInputError([&] { TargetTrack::Load(bad); }, {bad + ":2", "strictly increasing"});
  WriteFile(bad, "0,63.43,10.39,0,0.03,NaN\n1,63.43,10.39,0,0.03,0.05\n");
  ExpectInputError([&] { TargetTrack::Load(bad); }, {bad + ":1", "std_v [m]", "finite"});
}

TEST_CASE("FormatDouble reads back exactly and stays short", "[unit][core][nav]") {
  for (const double v : {0.1, 1.0 / 3.0, 63.430512345678901, -1e-300, 6378137.0, 1.8}) {
    CHECK(std::strtod(FormatDouble(v).c_str(), nullptr) == v);
  }
  CHECK(FormatDouble(1.8) == "1.8");
  CHECK(FormatDouble(0.1) == "0.1");
}
