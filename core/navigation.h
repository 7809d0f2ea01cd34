// Own-ship and target navigation: samples from nav0/data.csv and targetN/data.csv, interpolation,
// and geodesy (GeographicLib). Navigation frame: local NED around a reference lat/lon/alt.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/rigid3.h"

namespace stereocal {

// Geodetic <-> local NED around a reference point, via GeographicLib::LocalCartesian (which gives
// ENU; converted here and only here).
class LocalNed {
 public:
  LocalNed(double lat0_deg, double lon0_deg, double alt0_m);
  ~LocalNed();
  LocalNed(const LocalNed&);
  LocalNed& operator=(const LocalNed&);
  Eigen::Vector3d FromGeodetic(double lat_deg, double lon_deg, double alt_m) const;
  void ToGeodetic(const Eigen::Vector3d& ned, double* lat_deg, double* lon_deg,
                  double* alt_m) const;
  double lat0() const { return lat0_; }
  double lon0() const { return lon0_; }
  double alt0() const { return alt0_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double lat0_, lon0_, alt0_;
};

// One own-ship GNSS/INS sample (nav0/data.csv):
// #timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],
//  std_north [m],std_east [m],std_down [m]
struct NavSample {
  int64_t t_ns = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  double roll = 0, pitch = 0, yaw = 0;  // nav_from_body = Rz(yaw) Ry(pitch) Rx(roll)
  double std_north = 0, std_east = 0, std_down = 0;
};

// A time-sorted track of samples from one CSV file (nav0/data.csv, targetN/data.csv). Load and
// Save throw InputError naming the file and line: missing file, wrong column count, non-numeric
// or NaN values, timestamps not strictly increasing, fewer than 2 samples (own-ship track). The
// tracks below add their interpolation.
template <typename Track, typename Sample>
class SampleTrack {
 public:
  static Track Load(const std::string& csv_path);
  static void Save(const std::string& csv_path, const std::vector<Sample>& samples, bool force);
  const std::vector<Sample>& samples() const { return samples_; }

 protected:
  SampleTrack(std::vector<Sample> samples, const std::string& source);
  std::vector<Sample> samples_;
  std::string source_;
};

// Own-ship track. Positions are linearly interpolated in local NED, attitude by SLERP.
class NavTrack : public SampleTrack<NavTrack, NavSample> {
 public:
  NavTrack(std::vector<NavSample> samples, const std::string& source = "");

  int64_t begin_ns() const { return samples_.front().t_ns; }
  int64_t end_ns() const { return samples_.back().t_ns; }
  bool Covers(int64_t t_ns) const { return t_ns >= begin_ns() && t_ns <= end_ns(); }
  // Local frame: reference = first sample unless set.
  const LocalNed& frame() const { return *frame_; }
  void SetFrame(const LocalNed& frame);

  // nav_from_body at t (translation = body origin in local NED). Throws InputError when t is
  // outside [begin, end] (the message names the source file and the times).
  Rigid3 NavFromBody(int64_t t_ns) const;
  Eigen::Vector3d PositionNed(int64_t t_ns) const;

 private:
  std::vector<Eigen::Vector3d> ned_;
  std::shared_ptr<LocalNed> frame_;
  size_t Bracket(int64_t t_ns) const;  // index i with t_i <= t <= t_{i+1}
};

// Target GNSS sample (targetN/data.csv): #timestamp [ns],lat [deg],lon [deg],alt [m],std_h
// [m],std_v [m]
struct TargetSample {
  int64_t t_ns = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  double std_h = 0, std_v = 0;
};

class TargetTrack : public SampleTrack<TargetTrack, TargetSample> {
 public:
  explicit TargetTrack(std::vector<TargetSample> samples, const std::string& source = "");
  bool Covers(int64_t t_ns) const {
    return !samples_.empty() && t_ns >= samples_.front().t_ns && t_ns <= samples_.back().t_ns;
  }
  // Antenna position in the given local frame, linearly interpolated. Throws outside coverage.
  Eigen::Vector3d PositionNed(const LocalNed& frame, int64_t t_ns) const;
};

// --- Small text-file helpers shared by the nav, target, frame-list and tags files. ---

// One data line of a CSV file: its 1-based line number and its fields (trimmed).
struct CsvRow {
  int line = 0;
  std::vector<std::string> fields;
};

// Reads a comma-separated file: lines starting with '#' are comments/headers, blank lines and
// CRLF endings are tolerated; every other line must have exactly `num_columns` fields.
// Throws InputError "path:line: ..." (or "path: cannot open" when missing).
std::vector<CsvRow> ReadCsvRows(const std::string& path, size_t num_columns);
// Field `column` of `row` as a finite double / an int64; `name` is the column name for the
// message ("path:line: column 'lat [deg]': 'abc' is not a number").
double CsvDouble(const std::string& path, const CsvRow& row, size_t column,
                 const std::string& name);
int64_t CsvInt64(const std::string& path, const CsvRow& row, size_t column,
                 const std::string& name);
// Shortest decimal text that reads back to exactly `v` (%.15g when exact, else %.17g).
std::string FormatDouble(double v);

}  // namespace stereocal
