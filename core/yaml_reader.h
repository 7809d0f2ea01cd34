#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <climits>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace stereocal {

// How a message names the key: "image.supersample: what" (scenarios, the default) or
// "key 'target.square_m': what" (session.yaml, as docs/session-format.md and the bag tools spell
// it). Only the wording differs; both name the file, the line and the dotted key.
enum class YamlKeyStyle { kBare, kQuoted };

// Strict YAML access, the one reader for every YAML file the suite reads (session.yaml,
// scenarios, thresholds, suites, nightly config): every map lists its allowed keys (typos must not
// pass silently), every value is type-checked, and messages name the file, the line and the key
// path ("ownship.waypoints[2].t_s").
class YamlNode {
 public:
  // YAML::Node is a handle with no move constructor: taken by reference and copied once.
  YamlNode(const YAML::Node& n, std::string file, std::string key = "",
           YamlKeyStyle style = YamlKeyStyle::kBare)
      : YamlNode(n, std::move(file), std::move(key), style, -1) {}

  // "FILE:LINE: KEY: what". LINE is where yaml-cpp saw the node; a missing key reports the line
  // of the map it is missing from.
  [[noreturn]] void Fail(const std::string& what) const {
    std::string where = file_;
    if (line_ >= 0) where += ":" + std::to_string(line_ + 1);
    throw FileError(where, KeyText(key_) + what);
  }
  std::string Sub(const std::string& k) const { return key_.empty() ? k : key_ + "." + k; }

  // Checks that this is a map whose keys are all in `allowed` and none repeats. `shape` (e.g.
  // "{t_m: [x, y, z], rpy_deg: [roll, pitch, yaw]}") is shown when it is not a map.
  void ExpectMap(std::initializer_list<const char*> allowed, const std::string& shape = "") const {
    if (!IsMap()) Fail(shape.empty() ? std::string("expected a map") : "expected a map " + shape);
    std::set<std::string> ok(allowed.begin(), allowed.end()), seen;
    for (const auto& kv : n_) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
      const YamlNode at_key(kv.first, file_, Sub(k), style_, line_);
      if (!seen.insert(k).second) at_key.Fail("duplicate key");
      if (!ok.count(k)) {
        std::string list;
        for (const auto& a : ok) list += (list.empty() ? "" : ", ") + a;
        at_key.Fail("unknown key (allowed here: " + list + ")");
      }
    }
  }
  // A map with free keys (names chosen by the user, e.g. topic roles): its entries in file order,
  // each value named by its key. Keys must be text and must not repeat.
  std::vector<std::pair<std::string, YamlNode>> Entries(const std::string& shape = "") const {
    if (!IsMap()) Fail(shape.empty() ? std::string("expected a map") : "expected a map " + shape);
    std::vector<std::pair<std::string, YamlNode>> out;
    std::set<std::string> seen;
    for (const auto& kv : n_) {
      const YamlNode key_node(kv.first, file_, key_, style_, line_);
      const std::string k = key_node.String();
      if (!seen.insert(k).second)
        YamlNode(kv.first, file_, Sub(k), style_, line_).Fail("duplicate key");
      out.emplace_back(k, YamlNode(kv.second, file_, Sub(k), style_, key_node.line_));
    }
    return out;
  }
  bool Has(const char* k) const { return IsMap() && n_[k].IsDefined() && !n_[k].IsNull(); }
  bool IsMap() const { return n_.IsDefined() && n_.IsMap(); }
  bool IsScalar() const { return n_.IsDefined() && n_.IsScalar(); }
  bool IsSequence() const { return n_.IsDefined() && n_.IsSequence(); }
  // A missing key gives a node whose every typed read fails with "missing".
  YamlNode operator[](const char* k) const {
    return YamlNode(IsMap() ? n_[k] : YAML::Node(YAML::NodeType::Undefined), file_, Sub(k), style_,
                    line_);
  }
  // The value at `k`, which must be there: "missing (hint)" otherwise.
  YamlNode Required(const char* k, const std::string& hint = "") const {
    if (!Has(k)) (*this)[k].Fail(hint.empty() ? std::string("missing") : "missing (" + hint + ")");
    return (*this)[k];
  }
  YamlNode At(size_t i) const {
    return YamlNode(n_[i], file_, key_ + "[" + std::to_string(i) + "]", style_, line_);
  }
  size_t SeqSize() const {
    if (!IsSequence()) Fail("expected a list");
    return n_.size();
  }
  const YAML::Node& raw() const { return n_; }
  const std::string& file() const { return file_; }

  double Double() const {
    ExpectScalar("expected a number");
    try {
      const double v = n_.as<double>();
      if (!std::isfinite(v)) Fail("must be finite");
      return v;
    } catch (const YAML::Exception&) {
      Fail("expected a number, got '" + n_.Scalar() + "'");
    }
  }
  long long Int() const {
    ExpectScalar("expected an integer");
    try {
      return n_.as<long long>();
    } catch (const YAML::Exception&) {
      Fail("expected an integer, got '" + n_.Scalar() + "'");
    }
  }
  bool Bool() const {
    ExpectScalar("expected true or false");
    try {
      return n_.as<bool>();
    } catch (const YAML::Exception&) {
      Fail("expected true or false, got '" + n_.Scalar() + "'");
    }
  }
  std::string String() const {
    ExpectScalar("expected a string");
    return n_.Scalar();
  }
  // Lists of `n_expected` values (any length when < 0). `shape` (e.g. "[width, height]") names
  // what the list means in the message.
  std::vector<double> Doubles(int n_expected = -1, const std::string& shape = "") const {
    return List<double>(n_expected, shape, "numbers", [](const YamlNode& e) { return e.Double(); });
  }
  std::vector<int> Ints(int n_expected = -1, const std::string& shape = "") const {
    return List<int>(n_expected, shape, "integers", [](const YamlNode& e) {
      const long long v = e.Int();
      if (v < INT_MIN || v > INT_MAX) e.Fail("integer " + std::to_string(v) + " is out of range");
      return static_cast<int>(v);
    });
  }
  Eigen::Vector3d Vec3(const std::string& shape = "") const {
    const auto v = Doubles(3, shape);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Vector2d Vec2(const std::string& shape = "") const {
    const auto v = Doubles(2, shape);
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
  // `fallback_line`: the line of the enclosing node, for nodes yaml-cpp has no mark for.
  YamlNode(const YAML::Node& n, std::string file, std::string key, YamlKeyStyle style,
           int fallback_line)
      : n_(n), file_(std::move(file)), key_(std::move(key)), style_(style) {
    line_ = n_.IsDefined() && n_.Mark().line >= 0 ? n_.Mark().line : fallback_line;
  }

  std::string KeyText(const std::string& key) const {
    if (style_ == YamlKeyStyle::kQuoted) return key.empty() ? "" : "key '" + key + "': ";
    return (key.empty() ? std::string("top level") : key) + ": ";
  }
  void ExpectScalar(const char* expected) const {
    if (!n_.IsDefined()) Fail("missing");
    if (!n_.IsScalar()) Fail(expected);
  }
  template <typename T, typename ReadOne>
  std::vector<T> List(int n_expected, const std::string& shape, const char* items,
                      ReadOne read_one) const {
    const std::string count =
        n_expected >= 0 ? std::to_string(n_expected) + " " + items : std::string();
    const std::string want = shape.empty() ? (count.empty() ? "a list" : "a list of " + count)
                                           : (count.empty() ? shape : shape + " (" + count + ")");
    if (!IsSequence()) Fail(n_.IsDefined() ? "expected " + want : "missing (" + want + ")");
    const size_t n = n_.size();
    if (n_expected >= 0 && static_cast<int>(n) != n_expected)
      Fail("expected " + want + ", got " + std::to_string(n));
    std::vector<T> v;
    for (size_t i = 0; i < n; ++i) v.push_back(read_one(At(i)));
    return v;
  }

  YAML::Node n_;
  std::string file_, key_;
  YamlKeyStyle style_ = YamlKeyStyle::kBare;
  int line_ = -1;  // 0-based; -1 unknown
};

namespace yaml_reader_internal {

// `load()`'s document as the root node of `file`; a syntax error is an InputError naming the file
// and line.
template <typename Load>
YamlNode LoadOrFail(const std::string& file, YamlKeyStyle style, Load load) {
  try {
    return YamlNode(load(), file, "", style);
  } catch (const YAML::ParserException& e) {
    throw FileError(file + ":" + std::to_string(e.mark.line + 1),
                    std::string("not valid YAML: ") + e.msg);
  } catch (const YAML::Exception& e) {
    throw FileError(file, std::string("not valid YAML: ") + e.what());
  }
}

}  // namespace yaml_reader_internal

// Parses YAML text read from `file` (named in messages); a syntax error is an InputError naming
// the file and line.
inline YamlNode ParseYaml(const std::string& text, const std::string& file,
                          YamlKeyStyle style = YamlKeyStyle::kBare) {
  return yaml_reader_internal::LoadOrFail(file, style, [&text] { return YAML::Load(text); });
}

// Parses a YAML file; a missing file or a syntax error is an InputError naming the file (and line).
inline YamlNode LoadYamlFile(const std::string& path, YamlKeyStyle style = YamlKeyStyle::kBare) {
  if (!std::filesystem::is_regular_file(path)) throw FileError(path, "no such file");
  return yaml_reader_internal::LoadOrFail(path, style, [&path] { return YAML::LoadFile(path); });
}

}  // namespace stereocal
