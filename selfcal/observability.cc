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
  ReadJsonFields(j, path,
                 {{"name", JsonInto(&c.name, JsonString)},
                  {"held_by_prior", JsonInto(&c.held_by_prior, JsonBool)},
                  {"prior_sigma", JsonInto(&c.prior_sigma, SigmaOf)},
                  {"posterior_sigma", JsonInto(&c.posterior_sigma, SigmaOf)},
                  {"data_sigma", JsonInto(&c.data_sigma, SigmaOf)},
                  {"systematic_sigma", JsonInto(&c.systematic_sigma, SigmaOf)},
                  {"consider_sigma", JsonInto(&c.consider_sigma, SigmaOf)},
                  {"split_sigmas", JsonInto(&c.split_sigmas, SigmaOf)},
                  {"split", JsonInto(&c.split_name, JsonString)},
                  {"held_reason", JsonInto(&c.held_reason, JsonString)}},
                 RefuseJsonKey("is not a key of the observability support"));
  return c;
}

json HalfJson(const SplitHalf& h) {
  return {{"rows", h.rows},
          {"estimate", JsonFiniteOrNull(h.estimate)},
          {"sigma", JsonFiniteOrNull(h.sigma)}};
}

int RowsOf(const json& j, const std::string& key) { return static_cast<int>(JsonNumber(j, key)); }

SplitHalf ParseHalf(const json& j, const std::string& path) {
  JsonObject(j, path);
  SplitHalf h;
  ReadJsonFields(j, path,
                 {{"rows", JsonInto(&h.rows, RowsOf)},
                  {"estimate", JsonInto(&h.estimate, JsonNumber)},
                  {"sigma", JsonInto(&h.sigma, SigmaOf)}},
                 RefuseJsonKey("is not a key of a split half"));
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
  ReadJsonFields(j, path,
                 {{"coordinate", JsonInto(&s.coordinate, JsonString)},
                  {"key", JsonInto(&s.key, JsonString)},
                  {"threshold", JsonInto(&s.threshold, JsonNumber)},
                  {"below", JsonInto(&s.below, ParseHalf)},
                  {"above", JsonInto(&s.above, ParseHalf)},
                  {"systematic_sigma", JsonInto(&s.systematic_sigma, JsonNumber)},
                  {"note", JsonInto(&s.note, JsonString)}},
                 RefuseJsonKey("is not a key of a coordinate split"));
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

// The components in the file's order (an object's keys, sorted).
std::vector<std::pair<std::string, double>> ComponentsOf(const json& j, const std::string& path) {
  std::vector<std::pair<std::string, double>> components;
  for (const auto& [name, v] : JsonObject(j, path).items())
    components.emplace_back(name, JsonNumber(v, path + "." + name));
  return components;
}

ObservedDirection ParseDirection(const json& j, const std::string& path) {
  JsonObject(j, path);
  ObservedDirection d;
  const auto sigma_in_prior = [&d](const json& value, const std::string& at) {
    if (!value.is_null()) d.data_sigma_in_prior_sigmas = JsonNumber(value, at);
  };
  ReadJsonFields(j, path,
                 {{"direction", JsonInto(&d.direction, JsonString)},
                  {"summary", JsonInto(&d.summary, JsonString)},
                  {"data_sigma_in_prior_sigmas", sigma_in_prior},
                  {"components", JsonInto(&d.components, ComponentsOf)}},
                 RefuseJsonKey("is not a key of a weak direction"));
  return d;
}

template <typename T, T (*parse_one)(const json&, const std::string&)>
std::vector<T> ParseList(const json& j, const std::string& key) {
  std::vector<T> out;
  for (size_t i = 0; i < JsonArray(j, key).size(); ++i)
    out.push_back(parse_one(j[i], JsonIndex(key, i)));
  return out;
}

// 'held_by_prior' is derived from 'support' (HeldByPrior), checked for its type only.
void CheckHeldByPrior(const json& value, const std::string& at) { JsonStrings(value, at); }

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
  ReadJsonFields(
      j, root,
      {{"support", JsonInto(&o.support, ParseList<CoordinateSupport, ParseSupport>)},
       {"weakest", JsonInto(&o.weakest, ParseList<ObservedDirection, ParseDirection>)},
       {"not_observable", JsonInto(&o.not_observable, JsonStrings)},
       {"note", JsonInto(&o.note, JsonString)},
       {"held_by_prior", CheckHeldByPrior},
       {"structured_residual_px", JsonInto(&o.structured_residual_px, JsonNumber)},
       {"systematic_floor_px", JsonInto(&o.systematic_floor_px, JsonNumber)},
       {"structured_coplanarity_whitened",
        JsonInto(&o.structured_coplanarity_whitened, JsonNumber)},
       {"depth_split", JsonInto(&o.depth_split, ParseList<CoordinateSplit, ParseSplit>)}},
      RefuseJsonKey("is not a key of the observability (docs/formats.md)"));
  return o;
}

}  // namespace stereocal::selfcal
