// `stereocal inspect`: summary of a valid session, JSON output, exit 2 with the message on bad
// input.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/session.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::RunCli;
using stereocal::test::TempDir;
using stereocal::test::WriteFile;
namespace fs = std::filesystem;

namespace {

std::string Contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// 10 stereo pairs at 10 Hz from t = 1 s; nav at 10 Hz over [nav_t0, nav_t1]; one target at 1 Hz.
void MakeSession(const std::string& dir, int64_t nav_t0 = 900'000'000,
                 int64_t nav_t1 = 2'100'000'000) {
  SessionInfo info;
  info.width = 64;
  info.height = 48;
  info.baseline_m = 1.8;
  TargetBoatSpec boat;
  boat.name = "target0";
  boat.size_m = Eigen::Vector3d(5, 2, 1.5);
  info.target_boats.push_back(boat);
  SessionWriter w(dir, info, true);
  for (int i = 0; i < 10; ++i) {
    const int64_t t = 1'000'000'000LL + i * 100'000'000LL;
    WriteFile(w.AddImage(0, t), "x");
    WriteFile(w.AddImage(1, t + 200'000), "x");
  }
  std::vector<NavSample> nav;
  for (int64_t t = nav_t0; t <= nav_t1; t += 100'000'000) {
    NavSample s;
    s.t_ns = t;
    s.lat_deg = 63.43;
    s.lon_deg = 10.39;
    nav.push_back(s);
  }
  w.WriteNav(nav);
  w.WriteTarget("target0", {{0, 63.431, 10.391, 0, 0.03, 0.06},
                            {3'000'000'000, 63.431, 10.392, 0, 0.03, 0.06}});
  w.TruthDir();
  w.Finish();
}

void CheckFails(const std::string& dir, const std::vector<std::string>& parts) {
  const auto r = RunCli("inspect --session " + dir);
  INFO("output: " << r.output);
  CHECK(r.exit_code == 2);
  for (const std::string& p : parts) CHECK(r.output.find(p) != std::string::npos);
}

}  // namespace

TEST_CASE("stereocal inspect summarises a valid session", "[integration][session]") {
  TempDir tmp("inspect");
  const std::string dir = tmp / "s";
  MakeSession(dir);
  const auto text = RunCli("inspect --session " + dir);
  INFO("output: " << text.output);
  CHECK(text.exit_code == 0);
  CHECK(text.output.find("cam0: 10 frames") != std::string::npos);
  CHECK(text.output.find("stereo pairs: 10") != std::string::npos);
  CHECK(text.output.find("nav0: 13 samples, 10.00 Hz") != std::string::npos);
  CHECK(text.output.find("target0: 2 samples") != std::string::npos);

  const auto json = RunCli("inspect --session " + dir + " --json");
  REQUIRE(json.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(json.output);
  CHECK(j["pairs"] == 10);
  CHECK(j["cameras"][1]["frames"] == 10);
  CHECK(j["max_abs_pair_dt_ns"] == 200'000);
  CHECK(j["span_s"].get<double>() == Approx(0.9002));
  CHECK(j["nav"]["samples"] == 13);
  CHECK(j["nav"]["rate_hz"].get<double>() == Approx(10.0));
  CHECK(j["nav"]["pairs_covered"] == 10);
  CHECK(j["targets"][0]["name"] == "target0");
  CHECK(j["has_truth"] == true);
  CHECK(j["image_size"][0] == 64);

  // Tighter pairing tolerance than the 0.2 ms offset: no pairs, an input error.
  const auto tight = RunCli("inspect --session " + dir + " --pair-tolerance-ms 0.1");
  CHECK(tight.exit_code == 2);
  CHECK(tight.output.find("pair") != std::string::npos);
  CHECK(RunCli("inspect --help").exit_code == 0);
  CHECK(RunCli("inspect").exit_code == 2);  // --session is required
}

TEST_CASE("stereocal inspect: nav coverage gives a warning, or an error when nothing is covered",
          "[integration][session]") {
  TempDir tmp("inspectnav");
  const std::string dir = tmp / "s";
  MakeSession(dir, 1'450'000'000, 3'000'000'000);  // covers pairs at 1.5 .. 1.9 s only
  const auto r = RunCli("inspect --session " + dir);
  INFO("output: " << r.output);
  CHECK(r.exit_code == 0);
  CHECK(r.output.find("warning: nav0/data.csv covers only 5 of 10 stereo pairs") !=
        std::string::npos);
  const auto strict = RunCli("inspect --session " + dir + " --strict");
  CHECK(strict.exit_code == 2);
  CHECK(strict.output.find("covers only 5 of 10") != std::string::npos);

  MakeSession(dir, 5'000'000'000, 6'000'000'000);
  CheckFails(dir, {"nav0/data.csv", "covers none of the 10 stereo pairs"});
}

TEST_CASE("stereocal inspect exits 2 naming the file and the problem", "[integration][session]") {
  TempDir tmp("inspectbad");
  const std::string dir = tmp / "s";
  SECTION("missing folder") { CheckFails(tmp / "none", {"none", "does not exist"}); }
  SECTION("NaN in nav") {
    MakeSession(dir);
    std::string nav = Contents(dir + "/nav0/data.csv");
    const size_t line3 = nav.find('\n', nav.find('\n', nav.find('\n') + 1) + 1) + 1;
    nav.replace(nav.find(",63.43,", line3), 7, ",nan,");
    WriteFile(dir + "/nav0/data.csv", nav);
    CheckFails(dir, {dir + "/nav0/data.csv:4", "lat [deg]", "finite"});
  }
  SECTION("non-monotonic nav timestamps") {
    MakeSession(dir);
    WriteFile(dir + "/nav0/data.csv",
              Contents(dir + "/nav0/data.csv") + "1000000000,63.43,10.39,0,0,0,0,0,0,0\n");
    CheckFails(dir, {dir + "/nav0/data.csv:15", "strictly increasing"});
  }
  SECTION("wrong column count in target") {
    MakeSession(dir);
    WriteFile(dir + "/target0/data.csv",
              Contents(dir + "/target0/data.csv") + "4000000000,63.43,10.39\n");
    CheckFails(dir, {dir + "/target0/data.csv:4", "expected 6", "found 3"});
  }
  SECTION("missing image file") {
    MakeSession(dir);
    fs::remove(dir + "/cam1/data/1300200000.png");
    CheckFails(dir, {dir + "/cam1/data.csv:5", "1300200000.png", "does not exist"});
  }
  SECTION("unknown session.yaml key") {
    MakeSession(dir);
    WriteFile(dir + "/session.yaml", Contents(dir + "/session.yaml") + "baseline: 2\n");
    CheckFails(dir, {dir + "/session.yaml", "'baseline'", "unknown key"});
  }
  SECTION("wrong type in session.yaml") {
    MakeSession(dir);
    std::string yaml = Contents(dir + "/session.yaml");
    yaml.replace(yaml.find("image_size: [64, 48]"), 20, "image_size: big");
    WriteFile(dir + "/session.yaml", yaml);
    CheckFails(dir, {dir + "/session.yaml", "'image_size'", "[width, height]"});
  }
  SECTION("missing session.yaml") {
    MakeSession(dir);
    fs::remove(dir + "/session.yaml");
    CheckFails(dir, {dir + "/session.yaml", "does not exist"});
  }
  SECTION("empty session") {
    MakeSession(dir);
    WriteFile(dir + "/cam0/data.csv", "#timestamp [ns],filename\n");
    CheckFails(dir, {dir + "/cam0/data.csv", "no frames"});
  }
}
