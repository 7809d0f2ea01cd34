#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"

namespace stereocal {

// Strict YAML access, the one reader for every YAML file the suite reads (session.yaml,
// scenarios, thresholds, suites, nightly config): every map lists its allowed keys (typos must not pass silently), every
// value is type-checked, and messages name the file and the key path ("ownship.waypoints[2].t_s").
class YamlNode {
 public:
  YamlNode(YAML::Node n, std::string file, std::string key = "")
      : n_(std::move(n)), file_(std::move(file)), key_(std::move(key)) {}

  // "FILE:LINE: KEY: what" (the line where yaml-cpp saw the node, when it has one).
  [[noreturn]] void Fail(const std::string& what) const {
    std::string where = file_;
    const YAML::Mark mark = n_.Mark();
    if (mark.line >= 0) where += ":" + std::to_string(mark.line + 1);
    throw FileError(where, (key_.empty() ? std::string("top level") : key_) + ": " + what);
  }
  std::string Sub(const std::string& k) const { return key_.empty() ? k : key_ + "." + k; }

  void ExpectMap(std::initializer_list<const char*> allowed) const {
    if (!n_.IsMap()) Fail("expected a map");
    std::set<std::string> ok(allowed.begin(), allowed.end()), seen;
    for (const auto& kv : n_) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      if (!seen.insert(k).second) throw FileError(file_, Sub(k) + ": duplicate key");
      if (!ok.count(k)) {
        std::string list;
        for (const auto& a : ok) list += (list.empty() ? "" : ", ") + a;
        throw FileError(file_, Sub(k) + ": unknown key (allowed here: " + list + ")");
      }
    }
  }
  bool Has(const char* k) const { return n_.IsMap() && n_[k].IsDefined() && !n_[k].IsNull(); }
  YamlNode operator[](const char* k) const { return YamlNode(n_[k], file_, Sub(k)); }
  YamlNode At(size_t i) const {
    return YamlNode(n_[i], file_, key_ + "[" + std::to_string(i) + "]");
  }
  size_t SeqSize() const {
    if (!n_.IsSequence()) Fail("expected a list");
    return n_.size();
  }
  const YAML::Node& raw() const { return n_; }
  const std::string& file() const { return file_; }

  double Double() const {
    if (!n_.IsScalar()) Fail("expected a number");
    try {
      const double v = n_.as<double>();
      if (!std::isfinite(v)) Fail("must be finite");
      return v;
    } catch (const YAML::Exception&) {
      Fail("expected a number, got '" + n_.as<std::string>() + "'");
    }
  }
  long long Int() const {
    if (!n_.IsScalar()) Fail("expected an integer");
    try {
      return n_.as<long long>();
    } catch (const YAML::Exception&) {
      Fail("expected an integer, got '" + n_.as<std::string>() + "'");
    }
  }
  bool Bool() const {
    if (!n_.IsScalar()) Fail("expected true or false");
    try {
      return n_.as<bool>();
    } catch (const YAML::Exception&) {
      Fail("expected true or false, got '" + n_.as<std::string>() + "'");
    }
  }
  std::string String() const {
    if (!n_.IsScalar()) Fail("expected a string");
    return n_.as<std::string>();
  }
  std::vector<double> Doubles(int n_expected = -1) const {
    const size_t n = SeqSize();
    if (n_expected >= 0 && static_cast<int>(n) != n_expected)
      Fail("expected a list of " + std::to_string(n_expected) + " numbers, got " + std::to_string(n));
    std::vector<double> v;
    for (size_t i = 0; i < n; ++i) v.push_back(At(i).Double());
    return v;
  }
  Eigen::Vector3d Vec3() const {
    const auto v = Doubles(3);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Vector2d Vec2() const {
    const auto v = Doubles(2);
    return Eigen::Vector2d(v[0], v[1]);
  }

  // Optional typed reads with range checks.
  void Get(const char* k, double* out, double lo = -INFINITY, double hi = INFINITY,
           bool lo_open = false) const {
    if (!Has(k)) return;
    const double v = (*this)[k].Double();
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream s;
      s << "value " << v << " out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      (*this)[k].Fail(s.str());
    }
    *out = v;
  }
  void Get(const char* k, int* out, long long lo, long long hi) const {
    if (!Has(k)) return;
    const long long v = (*this)[k].Int();
    if (v < lo || v > hi) {
      std::ostringstream s;
      s << "value " << v << " out of range [" << lo << ", " << hi << "]";
      (*this)[k].Fail(s.str());
    }
    *out = static_cast<int>(v);
  }
  void Get(const char* k, bool* out) const {
    if (Has(k)) *out = (*this)[k].Bool();
  }
  void Get(const char* k, std::string* out) const {
    if (Has(k)) *out = (*this)[k].String();
  }
  void Get(const char* k, Eigen::Vector3d* out) const {
    if (Has(k)) *out = (*this)[k].Vec3();
  }
  void Get(const char* k, Eigen::Vector2d* out) const {
    if (Has(k)) *out = (*this)[k].Vec2();
  }
  void GetNonNegative(const char* k, Eigen::Vector3d* out) const {
    if (!Has(k)) return;
    *out = (*this)[k].Vec3();
    if ((out->array() < 0).any()) (*this)[k].Fail("values must not be negative");
  }
  void GetPositive(const char* k, Eigen::Vector3d* out) const {
    if (!Has(k)) return;
    *out = (*this)[k].Vec3();
    if ((out->array() <= 0).any()) (*this)[k].Fail("values must be positive");
  }

 private:
  YAML::Node n_;
  std::string file_, key_;
};

// Parses a YAML file; a missing file or a syntax error is an InputError naming the file (and line).
inline YamlNode LoadYamlFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw FileError(path, "no such file");
  try {
    return YamlNode(YAML::LoadFile(path), path);
  } catch (const YAML::ParserException& e) {
    throw FileError(path + ":" + std::to_string(e.mark.line + 1), std::string("not valid YAML: ") + e.msg);
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("not valid YAML: ") + e.what());
  }
}

}  // namespace stereocal
