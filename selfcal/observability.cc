// calibration.json 'observability', written and read by one pair (observability.h).
#include "selfcal/observability.h"

#include <cmath>
#include <limits>

#include "core/json_fields.h"

namespace stereocal::selfcal {

namespace {

using nlohmann::json;

// A sigma written as null is one nothing bounds.
double SigmaOf(const json& j, const std::string& key) {
  const double v = JsonNumber(j, key);
  return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
}

json SupportJson(const CoordinateSupport& c) {
  return {{"name", c.name},
          {"prior_sigma", JsonFiniteOrNull(c.prior_sigma)},
          {"posterior_sigma", JsonFiniteOrNull(c.posterior_sigma)},
          {"data_sigma", JsonFiniteOrNull(c.data_sigma)},
          {"systematic_sigma", JsonFiniteOrNull(c.systematic_sigma)},
          {"consider_sigma", JsonFiniteOrNull(c.consider_sigma)},
          {"split_sigmas", JsonFiniteOrNull(c.split_sigmas)},
          {"split", c.split_name},
          {"held_by_prior", c.held_by_prior},
          {"held_reason", c.held_reason}};
}

CoordinateSupport ParseSupport(const json& j, const std::string& path) {
  JsonObject(j, path);
  CoordinateSupport c;
  for (const auto& [key, value] : j.items()) {
    const std::string at = path + "." + key;
    if (key == "name") {
      c.name = JsonString(value, at);
    } else if (key == "held_by_prior") {
      c.held_by_prior = JsonBool(value, at);
    } else if (key == "prior_sigma") {
      c.prior_sigma = SigmaOf(value, at);
    } else if (key == "posterior_sigma") {
      c.posterior_sigma = SigmaOf(value, at);
    } else if (key == "data_sigma") {
      c.data_sigma = SigmaOf(value, at);
    } else if (key == "systematic_sigma") {
      c.systematic_sigma = SigmaOf(value, at);
    } else if (key == "consider_sigma") {
      c.consider_sigma = SigmaOf(value, at);
    } else if (key == "split_sigmas") {
      c.split_sigmas = SigmaOf(value, at);
    } else if (key == "split") {
      c.split_name = JsonString(value, at);
    } else if (key == "held_reason") {
      c.held_reason = JsonString(value, at);
    } else {
      BadJsonField(at, "is not a key of the observability support");
    }
  }
  return c;
}

json HalfJson(const SplitHalf& h) {
  return {{"rows", h.rows},
          {"estimate", JsonFiniteOrNull(h.estimate)},
          {"sigma", JsonFiniteOrNull(h.sigma)}};
}

SplitHalf ParseHalf(const json& j, const std::string& path) {
  JsonObject(j, path);
  SplitHalf h;
  for (const auto& [key, value] : j.items()) {
    const std::string at = path + "." + key;
    if (key == "rows") {
      h.rows = static_cast<int>(JsonNumber(value, at));
    } else if (key == "estimate") {
      h.estimate = JsonNumber(value, at);
    } else if (key == "sigma") {
      h.sigma = SigmaOf(value, at);
    } else {
      BadJsonField(at, "is not a key of a split half");
    }
  }
  return h;
}

json SplitJson(const CoordinateSplit& s) {
  return {{"coordinate", s.coordinate},
          {"key", s.key},
          {"threshold", s.threshold},
          {"below", HalfJson(s.below)},
          {"above", HalfJson(s.above)},
          {"systematic_sigma", s.systematic_sigma},
          {"note", s.note}};
}

CoordinateSplit ParseSplit(const json& j, const std::string& path) {
  JsonObject(j, path);
  CoordinateSplit s;
  for (const auto& [key, value] : j.items()) {
    const std::string at = path + "." + key;
    if (key == "coordinate") {
      s.coordinate = JsonString(value, at);
    } else if (key == "key") {
      s.key = JsonString(value, at);
    } else if (key == "threshold") {
      s.threshold = JsonNumber(value, at);
    } else if (key == "below" || key == "above") {
      (key == "below" ? s.below : s.above) = ParseHalf(value, at);
    } else if (key == "systematic_sigma") {
      s.systematic_sigma = JsonNumber(value, at);
    } else if (key == "note") {
      s.note = JsonString(value, at);
    } else {
      BadJsonField(at, "is not a key of a coordinate split");
    }
  }
  return s;
}

json DirectionJson(const ObservedDirection& d) {
  json components = json::object();
  for (const auto& [name, v] : d.components) components[name] = v;
  json j = {{"direction", d.direction}, {"summary", d.summary}, {"components", components}};
  j["data_sigma_in_prior_sigmas"] = d.data_sigma_in_prior_sigmas
                                        ? JsonFiniteOrNull(*d.data_sigma_in_prior_sigmas)
                                        : json(nullptr);
  return j;
}

ObservedDirection ParseDirection(const json& j, const std::string& path) {
  JsonObject(j, path);
  ObservedDirection d;
  for (const auto& [key, value] : j.items()) {
    const std::string at = path + "." + key;
    if (key == "direction") {
      d.direction = JsonString(value, at);
    } else if (key == "summary") {
      d.summary = JsonString(value, at);
    } else if (key == "data_sigma_in_prior_sigmas") {
      if (!value.is_null()) d.data_sigma_in_prior_sigmas = JsonNumber(value, at);
    } else if (key == "components") {
      for (const auto& [name, v] : JsonObject(value, at).items())
        d.components.emplace_back(name, JsonNumber(v, at + "." + name));
    } else {
      BadJsonField(at, "is not a key of a weak direction");
    }
  }
  return d;
}

template <typename T, typename F>
std::vector<T> ParseList(const json& j, const std::string& key, F parse_one) {
  std::vector<T> out;
  for (size_t i = 0; i < JsonArray(j, key).size(); ++i)
    out.push_back(parse_one(j[i], JsonIndex(key, i)));
  return out;
}

}  // namespace

std::vector<std::string> Observability::HeldByPrior() const {
  std::vector<std::string> held;
  for (const CoordinateSupport& c : support)
    if (c.held_by_prior) held.push_back(c.name);
  return held;
}

json ToJson(const Observability& o) {
  json support = json::array(), weakest = json::array();
  for (const CoordinateSupport& c : o.support) support.push_back(SupportJson(c));
  for (const ObservedDirection& d : o.weakest) weakest.push_back(DirectionJson(d));
  json j = {{"support", support},
            {"held_by_prior", o.HeldByPrior()},
            {"weakest", weakest},
            {"not_observable", o.not_observable},
            {"note", o.note}};
  const std::pair<const char*, const std::optional<double>*> floors[] = {
      {"structured_residual_px", &o.structured_residual_px},
      {"systematic_floor_px", &o.systematic_floor_px},
      {"structured_coplanarity_whitened", &o.structured_coplanarity_whitened}};
  for (const auto& [key, value] : floors)
    if (value->has_value()) j[key] = JsonFiniteOrNull(**value);
  if (!o.depth_split.empty()) {
    j["depth_split"] = json::array();
    for (const CoordinateSplit& s : o.depth_split) j["depth_split"].push_back(SplitJson(s));
  }
  return j;
}

Observability ParseObservability(const json& j) {
  const std::string root = "observability";
  JsonObject(j, root);
  Observability o;
  for (const auto& [key, value] : j.items()) {
    const std::string at = root + "." + key;
    if (key == "support") {
      o.support = ParseList<CoordinateSupport>(value, at, ParseSupport);
    } else if (key == "weakest") {
      o.weakest = ParseList<ObservedDirection>(value, at, ParseDirection);
    } else if (key == "not_observable") {
      o.not_observable = JsonStrings(value, at);
    } else if (key == "note") {
      o.note = JsonString(value, at);
    } else if (key == "held_by_prior") {
      JsonStrings(value, at);  // derived from 'support' (HeldByPrior), checked for its type only
    } else if (key == "structured_residual_px") {
      o.structured_residual_px = JsonNumber(value, at);
    } else if (key == "systematic_floor_px") {
      o.systematic_floor_px = JsonNumber(value, at);
    } else if (key == "structured_coplanarity_whitened") {
      o.structured_coplanarity_whitened = JsonNumber(value, at);
    } else if (key == "depth_split") {
      o.depth_split = ParseList<CoordinateSplit>(value, at, ParseSplit);
    } else {
      BadJsonField(at, "is not a key of the observability (docs/formats.md)");
    }
  }
  return o;
}

}  // namespace stereocal::selfcal
