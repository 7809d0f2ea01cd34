// Navigation: geodesy through GeographicLib, nav/target CSV files, interpolation.
#include "core/navigation.h"

#include <GeographicLib/LocalCartesian.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "core/atomic_file.h"
#include "core/error.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace {
// Latitudes beyond the poles are errors; longitudes may be unwrapped by a receiver by up to
// one and a half turns.
constexpr double kMaxAbsLatDeg = 90.0, kMaxAbsLonDeg = 540.0;
}  // namespace

// ---------------------------------------------------------------------------------------------
// LocalNed

struct LocalNed::Impl {
  GeographicLib::LocalCartesian enu;  // WGS84, east-north-up around the reference point
};

LocalNed::LocalNed(double lat0_deg, double lon0_deg, double alt0_m)
    : lat0_(lat0_deg), lon0_(lon0_deg), alt0_(alt0_m) {
  if (!std::isfinite(lat0_deg) || !std::isfinite(lon0_deg) || !std::isfinite(alt0_m) ||
      std::abs(lat0_deg) > kMaxAbsLatDeg) {
    throw InputError("LocalNed: invalid reference point lat " + FormatDouble(lat0_deg) + " lon " +
                     FormatDouble(lon0_deg) + " alt " + FormatDouble(alt0_m));
  }
  impl_ = std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(lat0_deg, lon0_deg, alt0_m)});
}

LocalNed::~LocalNed() = default;

LocalNed::LocalNed(const LocalNed& other)
    : impl_(std::make_unique<Impl>(*other.impl_)),
      lat0_(other.lat0_),
      lon0_(other.lon0_),
      alt0_(other.alt0_) {}

LocalNed& LocalNed::operator=(const LocalNed& other) {
  if (this != &other) {
    impl_ = std::make_unique<Impl>(*other.impl_);
    lat0_ = other.lat0_;
    lon0_ = other.lon0_;
    alt0_ = other.alt0_;
  }
  return *this;
}

// The one place where GeographicLib's ENU becomes the suite's NED: n = y_enu, e = x_enu,
// d = -z_enu.
Eigen::Vector3d LocalNed::FromGeodetic(double lat_deg, double lon_deg, double alt_m) const {
  double east = 0, north = 0, up = 0;
  impl_->enu.Forward(lat_deg, lon_deg, alt_m, east, north, up);
  return Eigen::Vector3d(north, east, -up);
}

void LocalNed::ToGeodetic(const Eigen::Vector3d& ned, double* lat_deg, double* lon_deg,
                          double* alt_m) const {
  double lat = 0, lon = 0, alt = 0;
  impl_->enu.Reverse(ned.y(), ned.x(), -ned.z(), lat, lon, alt);
  if (lat_deg) *lat_deg = lat;
  if (lon_deg) *lon_deg = lon;
  if (alt_m) *alt_m = alt;
}

// ---------------------------------------------------------------------------------------------
// CSV helpers

namespace {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::string Where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::string TimeText(int64_t t_ns) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%lld ns (%.9f s)", static_cast<long long>(t_ns),
                static_cast<double>(t_ns) * 1e-9);
  return buf;
}

}  // namespace

std::vector<CsvRow> ReadCsvRows(const std::string& path, size_t num_columns) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "file does not exist");
  if (fs::is_directory(path, ec)) throw FileError(path, "is a directory, expected a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open for reading");
  std::vector<CsvRow> rows;
  std::string text;
  int line_no = 0;
  while (std::getline(in, text)) {
    ++line_no;
    const std::string line = Trim(text);
    if (line.empty() || line[0] == '#') continue;
    CsvRow row;
    row.line = line_no;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) row.fields.push_back(Trim(field));
    if (!line.empty() && line.back() == ',') row.fields.push_back("");
    if (row.fields.size() != num_columns) {
      throw InputError(Where(path, line_no) + ": expected " + std::to_string(num_columns) +
                       " comma-separated columns, found " + std::to_string(row.fields.size()));
    }
    rows.push_back(std::move(row));
  }
  if (in.bad()) throw FileError(path, "read error");
  return rows;
}

namespace {

// The row's field `column`, refused when empty; `*where` receives the start of its messages.
const std::string& NonEmptyCsvField(const std::string& path, const CsvRow& row, size_t column,
                                    const std::string& name, std::string* where) {
  const std::string& f = row.fields.at(column);
  *where = Where(path, row.line) + ": column '" + name + "': ";
  if (f.empty()) throw InputError(*where + "empty value");
  return f;
}

}  // namespace

double CsvDouble(const std::string& path, const CsvRow& row, size_t column,
                 const std::string& name) {
  std::string where;
  const std::string& f = NonEmptyCsvField(path, row, column, name, &where);
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  if (end != f.c_str() + f.size()) throw InputError(where + "'" + f + "' is not a number");
  if (!std::isfinite(v) || errno == ERANGE) {
    throw InputError(where + "'" + f + "' is not a finite number (NaN/inf are not allowed)");
  }
  return v;
}

int64_t CsvInt64(const std::string& path, const CsvRow& row, size_t column,
                 const std::string& name) {
  std::string where;
  const std::string& f = NonEmptyCsvField(path, row, column, name, &where);
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(f.c_str(), &end, 10);
  if (end != f.c_str() + f.size()) {
    throw InputError(where + "'" + f + "' is not an integer (nanoseconds)");
  }
  if (errno == ERANGE) throw InputError(where + "'" + f + "' is out of the int64 range");
  return static_cast<int64_t>(v);
}

std::string FormatDouble(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  if (std::strtod(buf, nullptr) != v) std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// NavTrack

namespace {

// The CSV format of a track file, defined once for Load and Save: the timestamp column
// (int64 ns, always first) and then one column per double member of the sample.
template <typename Sample>
struct TrackColumn {
  const char* name;
  double Sample::*value;
};
constexpr const char* kTimeColumn = "timestamp [ns]";

constexpr TrackColumn<NavSample> kNavColumns[] = {
    {"lat [deg]", &NavSample::lat_deg},       {"lon [deg]", &NavSample::lon_deg},
    {"alt [m]", &NavSample::alt_m},           {"roll [rad]", &NavSample::roll},
    {"pitch [rad]", &NavSample::pitch},       {"yaw [rad]", &NavSample::yaw},
    {"std_north [m]", &NavSample::std_north}, {"std_east [m]", &NavSample::std_east},
    {"std_down [m]", &NavSample::std_down}};

constexpr TrackColumn<TargetSample> kTargetColumns[] = {{"lat [deg]", &TargetSample::lat_deg},
                                                        {"lon [deg]", &TargetSample::lon_deg},
                                                        {"alt [m]", &TargetSample::alt_m},
                                                        {"std_h [m]", &TargetSample::std_h},
                                                        {"std_v [m]", &TargetSample::std_v}};

// The columns of a track file, by its sample type.
template <typename Sample>
constexpr const auto& TrackColumns() {
  if constexpr (std::is_same_v<Sample, NavSample>) {
    return kNavColumns;
  } else {
    return kTargetColumns;
  }
}

// Rows of `csv_path` as samples; `lines` receives each sample's line number for messages.
template <typename Sample, size_t N>
std::vector<Sample> ReadTrackCsv(const std::string& csv_path,
                                 const TrackColumn<Sample> (&columns)[N], std::vector<int>* lines) {
  const std::vector<CsvRow> rows = ReadCsvRows(csv_path, 1 + N);
  std::vector<Sample> samples;
  samples.reserve(rows.size());
  for (const CsvRow& row : rows) {
    Sample s;
    s.t_ns = CsvInt64(csv_path, row, 0, kTimeColumn);
    for (size_t c = 0; c < N; ++c) {
      s.*columns[c].value = CsvDouble(csv_path, row, c + 1, columns[c].name);
    }
    samples.push_back(s);
    lines->push_back(row.line);
  }
  return samples;
}

// The header line and one line per sample; every double is written so that it reads back
// bit-exactly (FormatDouble: lat/lon to ~1e-15 deg, far below 1 mm).
template <typename Sample, size_t N>
std::string TrackCsvText(const std::vector<Sample>& samples,
                         const TrackColumn<Sample> (&columns)[N]) {
  std::string text = std::string("#") + kTimeColumn;
  for (const TrackColumn<Sample>& c : columns) text += std::string(",") + c.name;
  text += "\n";
  for (const Sample& s : samples) {
    text += std::to_string(static_cast<long long>(s.t_ns));
    for (const TrackColumn<Sample>& c : columns) text += "," + FormatDouble(s.*c.value);
    text += "\n";
  }
  return text;
}

// Where a sample came from: "file:line" when loaded, "file: sample i" when built in memory.
std::string SampleWhere(const std::string& source, const std::vector<int>& lines, size_t i) {
  const std::string src = source.empty() ? std::string("track") : source;
  if (i < lines.size()) return Where(src, lines[i]);
  return src + ": sample " + std::to_string(i);
}

// Checks shared by nav and target tracks; `lines` may be empty (samples built in memory).
template <typename Sample>
void CheckTimesAndPositions(const std::vector<Sample>& samples, const std::string& source,
                            const std::vector<int>& lines) {
  const std::string src = source.empty() ? std::string("track") : source;
  if (samples.size() < 2) {
    throw InputError(src + ": " + std::to_string(samples.size()) +
                     " sample(s); at least 2 are needed to interpolate");
  }
  for (size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (!std::isfinite(s.lat_deg) || !std::isfinite(s.lon_deg) || !std::isfinite(s.alt_m)) {
      throw InputError(SampleWhere(source, lines, i) + ": position is not finite");
    }
    if (std::abs(s.lat_deg) > kMaxAbsLatDeg) {
      throw InputError(SampleWhere(source, lines, i) + ": latitude " + FormatDouble(s.lat_deg) +
                       " deg is outside [-90, 90]");
    }
    if (std::abs(s.lon_deg) > kMaxAbsLonDeg) {
      throw InputError(SampleWhere(source, lines, i) + ": longitude " + FormatDouble(s.lon_deg) +
                       " deg is outside [-540, 540]");
    }
    if (i > 0 && s.t_ns <= samples[i - 1].t_ns) {
      throw InputError(SampleWhere(source, lines, i) + ": timestamp " + std::to_string(s.t_ns) +
                       " is not after the previous one (" + std::to_string(samples[i - 1].t_ns) +
                       "); timestamps must be strictly increasing");
    }
  }
}

void CheckSamples(const std::vector<NavSample>& samples, const std::string& source,
                  const std::vector<int>& lines) {
  CheckTimesAndPositions(samples, source, lines);
  for (size_t i = 0; i < samples.size(); ++i) {
    const NavSample& s = samples[i];
    if (!std::isfinite(s.roll) || !std::isfinite(s.pitch) || !std::isfinite(s.yaw)) {
      throw InputError(SampleWhere(source, lines, i) + ": attitude is not finite");
    }
    if (!(s.std_north >= 0) || !(s.std_east >= 0) || !(s.std_down >= 0) ||
        !std::isfinite(s.std_north + s.std_east + s.std_down)) {
      throw InputError(SampleWhere(source, lines, i) +
                       ": standard deviations must be finite and >= 0");
    }
  }
}

void CheckSamples(const std::vector<TargetSample>& samples, const std::string& source,
                  const std::vector<int>& lines) {
  CheckTimesAndPositions(samples, source, lines);
  for (size_t i = 0; i < samples.size(); ++i) {
    const TargetSample& s = samples[i];
    if (!(s.std_h >= 0) || !(s.std_v >= 0) || !std::isfinite(s.std_h + s.std_v)) {
      throw InputError(SampleWhere(source, lines, i) +
                       ": standard deviations must be finite and >= 0");
    }
  }
}

// A track file's samples, checked (the messages name the file and line).
template <typename Sample, size_t N>
std::vector<Sample> LoadTrackSamples(const std::string& csv_path,
                                     const TrackColumn<Sample> (&columns)[N]) {
  std::vector<int> lines;
  std::vector<Sample> samples = ReadTrackCsv(csv_path, columns, &lines);
  CheckSamples(samples, csv_path, lines);
  return samples;
}

// Checked before anything is written: a track file the suite writes always reads back.
template <typename Sample, size_t N>
void SaveTrackSamples(const std::string& csv_path, const std::vector<Sample>& samples,
                      const TrackColumn<Sample> (&columns)[N], bool force) {
  CheckSamples(samples, csv_path + " (being written)", {});
  WriteTextFileAtomic(csv_path, TrackCsvText(samples, columns), force);
}

// i with t_i <= t <= t_{i+1}; `times` has at least 2 entries and t is inside.
template <typename Sample>
size_t BracketOf(const std::vector<Sample>& samples, int64_t t_ns) {
  auto it = std::upper_bound(samples.begin(), samples.end(), t_ns,
                             [](int64_t t, const Sample& s) { return t < s.t_ns; });
  size_t i = static_cast<size_t>(it - samples.begin());
  i = i == 0 ? 0 : i - 1;
  return std::min(i, samples.size() - 2);
}

template <typename Sample>
double FractionBetween(const Sample& a, const Sample& b, int64_t t_ns) {
  return static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
}

std::string CoverageError(const std::string& source, int64_t t_ns, int64_t begin, int64_t end) {
  return (source.empty() ? std::string("track") : source) + ": time " + TimeText(t_ns) +
         " is outside the covered interval [" + TimeText(begin) + ", " + TimeText(end) + "]";
}

}  // namespace

template <typename Track, typename Sample>
Track SampleTrack<Track, Sample>::Load(const std::string& csv_path) {
  return Track(LoadTrackSamples(csv_path, TrackColumns<Sample>()), csv_path);
}

template <typename Track, typename Sample>
void SampleTrack<Track, Sample>::Save(const std::string& csv_path,
                                      const std::vector<Sample>& samples, bool force) {
  SaveTrackSamples(csv_path, samples, TrackColumns<Sample>(), force);
}

template <typename Track, typename Sample>
SampleTrack<Track, Sample>::SampleTrack(std::vector<Sample> samples, const std::string& source)
    : samples_(std::move(samples)), source_(source) {
  CheckSamples(samples_, source_, {});
}

template class SampleTrack<NavTrack, NavSample>;
template class SampleTrack<TargetTrack, TargetSample>;

NavTrack::NavTrack(std::vector<NavSample> samples, const std::string& source)
    : SampleTrack(std::move(samples), source) {
  const NavSample& s0 = samples_.front();
  SetFrame(LocalNed(s0.lat_deg, s0.lon_deg, s0.alt_m));
}

void NavTrack::SetFrame(const LocalNed& frame) {
  frame_ = std::make_shared<LocalNed>(frame);
  ned_.clear();
  ned_.reserve(samples_.size());
  for (const NavSample& s : samples_)
    ned_.push_back(frame_->FromGeodetic(s.lat_deg, s.lon_deg, s.alt_m));
}

size_t NavTrack::Bracket(int64_t t_ns) const {
  if (!Covers(t_ns)) throw InputError(CoverageError(source_, t_ns, begin_ns(), end_ns()));
  return BracketOf(samples_, t_ns);
}

Eigen::Vector3d NavTrack::PositionNed(int64_t t_ns) const {
  const size_t i = Bracket(t_ns);
  const double a = FractionBetween(samples_[i], samples_[i + 1], t_ns);
  return (1.0 - a) * ned_[i] + a * ned_[i + 1];
}

Rigid3 NavTrack::NavFromBody(int64_t t_ns) const {
  const size_t i = Bracket(t_ns);
  const NavSample& s0 = samples_[i];
  const NavSample& s1 = samples_[i + 1];
  const double a = FractionBetween(s0, s1, t_ns);
  return InterpolatePose(Rigid3::FromRollPitchYaw(s0.roll, s0.pitch, s0.yaw, ned_[i]),
                         Rigid3::FromRollPitchYaw(s1.roll, s1.pitch, s1.yaw, ned_[i + 1]), a);
}

// ---------------------------------------------------------------------------------------------
// TargetTrack

TargetTrack::TargetTrack(std::vector<TargetSample> samples, const std::string& source)
    : SampleTrack(std::move(samples), source) {}

Eigen::Vector3d TargetTrack::PositionNed(const LocalNed& frame, int64_t t_ns) const {
  if (!Covers(t_ns)) {
    throw InputError(CoverageError(source_, t_ns, samples_.front().t_ns, samples_.back().t_ns));
  }
  const size_t i = BracketOf(samples_, t_ns);
  const TargetSample& s0 = samples_[i];
  const TargetSample& s1 = samples_[i + 1];
  const double a = FractionBetween(s0, s1, t_ns);
  // Interpolated in the local Cartesian frame, not in lat/lon (straight line between fixes).
  const Eigen::Vector3d p0 = frame.FromGeodetic(s0.lat_deg, s0.lon_deg, s0.alt_m);
  const Eigen::Vector3d p1 = frame.FromGeodetic(s1.lat_deg, s1.lon_deg, s1.alt_m);
  return (1.0 - a) * p0 + a * p1;
}

}  // namespace stereocal
