// calibration.json 'observability' (selfcal/observability.h): the written form reads back to the
// same values, unbounded sigmas go through null, and a wrong type names its key.
#include "selfcal/observability.h"

#include <catch2/catch.hpp>
#include <limits>

#include "core/error.h"

using namespace stereocal;
using namespace stereocal::selfcal;

namespace {

Observability Example() {
  Observability o;
  const double inf = std::numeric_limits<double>::infinity();
  o.support = {{"yaw", 3e-3, 1e-4, 1.2e-4, 2e-5, 0, 0, "", false, ""},
               {"right.cx", inf, 0.8, inf, 0, 0.3, 2.5, "left / right", true, "the prior decides"}};
  o.weakest = {{"right cx against relative yaw",
                "right cx against relative yaw: 3.2",
                3.2,
                {{"right.cx", 0.9}, {"yaw", -0.4}}},
               {"", "words only", std::nullopt, {}}};
  o.not_observable = {"baseline length"};
  o.note = "how";
  o.structured_residual_px = 0.12;
  o.systematic_floor_px = 0.12;
  o.depth_split = {CoordinateSplit{
      "focal.scale", "stereo depth, m", 18.5, {900, -0.015, 0.002}, {800, 0.0, inf}, 0, "why"}};
  return o;
}

}  // namespace

TEST_CASE("observability: written and read by one pair", "[selfcal][observability]") {
  const Observability o = Example();
  const nlohmann::json j = ToJson(o);
  // Unbounded sigmas are null in the file, as the schema allows.
  CHECK(j["support"][1]["prior_sigma"].is_null());
  CHECK(j["held_by_prior"] == nlohmann::json({"right.cx"}));
  CHECK(j["weakest"][1]["data_sigma_in_prior_sigmas"].is_null());
  const Observability back = ParseObservability(nlohmann::json::parse(j.dump()));
  REQUIRE(back.support.size() == 2);
  CHECK(back.support[0].name == "yaw");
  CHECK(back.support[0].posterior_sigma == 1e-4);
  CHECK(back.support[0].systematic_sigma == 2e-5);
  CHECK(back.support[1].prior_sigma == std::numeric_limits<double>::infinity());
  CHECK(back.support[1].consider_sigma == 0.3);
  CHECK(back.HeldByPrior() == std::vector<std::string>{"right.cx"});
  REQUIRE(back.weakest.size() == 2);
  CHECK(*back.weakest[0].data_sigma_in_prior_sigmas == 3.2);
  CHECK(back.weakest[0].components == o.weakest[0].components);
  CHECK_FALSE(back.weakest[1].data_sigma_in_prior_sigmas);
  CHECK(back.not_observable == o.not_observable);
  CHECK(back.note == "how");
  CHECK(back.support[1].split_sigmas == 2.5);
  CHECK(back.support[1].split_name == "left / right");
  CHECK(back.support[1].held_reason == "the prior decides");
  CHECK(*back.structured_residual_px == 0.12);
  CHECK(*back.systematic_floor_px == 0.12);
  CHECK_FALSE(back.structured_coplanarity_whitened);  // not reported: not written
  CHECK_FALSE(j.contains("structured_coplanarity_whitened"));
  REQUIRE(back.depth_split.size() == 1);
  CHECK(back.depth_split[0].threshold == 18.5);
  CHECK(back.depth_split[0].below.rows == 900);
  CHECK(back.depth_split[0].below.estimate == -0.015);
  CHECK(back.depth_split[0].above.sigma == std::numeric_limits<double>::infinity());
  CHECK(j["depth_split"][0]["above"]["sigma"].is_null());
  CHECK(back.depth_split[0].note == "why");
}

TEST_CASE("observability: a wrong type or an unknown key names the key",
          "[selfcal][observability]") {
  nlohmann::json j = ToJson(Example());
  j["support"][1]["data_sigma"] = "large";
  CHECK_THROWS_WITH(ParseObservability(j), Catch::Contains("observability.support[1].data_sigma") &&
                                               Catch::Contains("number"));
  nlohmann::json k = ToJson(Example());
  k["parameters"] = nlohmann::json::array();  // the layout the epipolar method wrote before
  CHECK_THROWS_AS(ParseObservability(k), InputError);
  CHECK_THROWS_WITH(ParseObservability(k), Catch::Contains("observability.parameters"));
}
