// make_index.py on hand-made records (label `unit`): threshold and robust trend alerts against
// hand-computed medians and MADs, the history upsert, the thresholds file check.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "tests/nightly/index_fixture.h"

using namespace stereocal::test;

namespace {

const char* kThresholds =
    "format: stereocal-nightly-thresholds/1\n"
    "limits: {yaw_change_deg: 0.2}\n"
    "trend: {nights: 5, min_nights: 3, robust_z: 4.0, metrics: [yaw_change_deg],\n"
    "        mad_floor: {yaw_change_deg: 0.001}}\n";

// Earlier nights: one session each, yaw change 0.010 0.014 0.006 0.010 0.012 deg (plus an older
// night outside the 5-night window that would move the median if it were used).
std::vector<nlohmann::json> EarlierNights() {
  const double yaw[] = {0.5, 0.010, 0.014, 0.006, 0.010, 0.012};
  std::vector<nlohmann::json> rows;
  for (int i = 0; i < 6; ++i)
    rows.push_back(Record("2026-11-0" + std::to_string(i + 1), "s", yaw[i]));
  return rows;
}

}  // namespace

TEST_CASE("make_index: threshold and robust-trend alerts, history upsert", "[nightly][unit]") {
  TempDir tmp("nightly-index");
  std::ofstream(tmp / "th.yaml") << kThresholds;
  WriteHistory(tmp / "history.jsonl", EarlierNights());
  auto rejected = Record("2026-11-07", "rejected", 0.011);
  rejected["accepted"] = false;
  const std::vector<nlohmann::json> night = {
      Record("2026-11-07", "steady", 0.015), Record("2026-11-07", "stepped", 0.030),
      Record("2026-11-07", "knocked", 0.25), rejected, Record("2026-11-07", "broken", 0, "no nav")};
  auto r = RunIndex(tmp.path(), "2026-11-07", night, tmp / "th.yaml");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json n = ReadJson(tmp / "night.json");
  CHECK(n["failed"] == 1);
  // Window: the last 5 earlier nights, median 0.010, MAD median(0, .004, .004, 0, .002) = 0.002.
  const double sigma = 1.4826 * 0.002;
  std::map<std::string, std::vector<nlohmann::json>> alerts;
  for (const auto& a : n["alerts"]) alerts[a["session"]].push_back(a);
  CHECK(alerts.count("steady") == 0);  // z = 0.005 / sigma = 1.7
  CHECK(alerts.count("broken") == 0);  // failed, listed as failed, not judged
  REQUIRE(alerts["stepped"].size() == 1);
  CHECK(alerts["stepped"][0]["kind"] == "trend");
  CHECK(std::abs(alerts["stepped"][0]["z"].get<double>() - 0.020 / sigma) < 1e-9);
  CHECK(std::abs(alerts["stepped"][0]["median"].get<double>() - 0.010) < 1e-12);
  REQUIRE(alerts["knocked"].size() == 2);  // beyond the 0.2 deg limit and the trend
  CHECK(alerts["knocked"][0]["kind"] == "threshold");
  CHECK(alerts["knocked"][1]["kind"] == "trend");
  REQUIRE(alerts["rejected"].size() == 1);
  CHECK(alerts["rejected"][0]["metric"] == "selfcal accepted");
  const std::string hist = ReadText(tmp / "history.jsonl");
  CHECK(std::count(hist.begin(), hist.end(), '\n') == 11);

  // The same night again: lines replaced, not added.
  r = RunIndex(tmp.path(), "2026-11-07", night, tmp / "th.yaml");
  REQUIRE(r.exit_code == 0);
  CHECK(ReadText(tmp / "history.jsonl") == hist);
}

TEST_CASE("make_index: no trend alert before min_nights earlier nights", "[nightly][unit]") {
  TempDir tmp("nightly-index-min");
  std::ofstream(tmp / "th.yaml") << kThresholds;
  auto rows = EarlierNights();
  WriteHistory(tmp / "history.jsonl", {rows[4], rows[5]});
  REQUIRE(
      RunIndex(tmp.path(), "2026-11-07", {Record("2026-11-07", "stepped", 0.030)}, tmp / "th.yaml")
          .exit_code == 0);
  CHECK(ReadJson(tmp / "night.json")["alerts"].empty());
}

TEST_CASE("make_index: a bad thresholds file is refused naming the key", "[nightly][unit]") {
  TempDir tmp("nightly-index-th");
  const std::string py = std::string(STEREOCAL_PYTHON) + " " + SourcePath("report/make_index.py") +
                         " check-thresholds ";
  CHECK(Run(py + SourcePath("workflows/nightly/thresholds.yaml")).exit_code == 0);
  std::ofstream(tmp / "a.yaml") << "format: stereocal-nightly-thresholds/1\ntrend: {robust_z: 0}\n";
  auto r = Run(py + (tmp / "a.yaml"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("trend.robust_z") != std::string::npos);
  std::ofstream(tmp / "b.yaml") << "limits: {}\n";
  r = Run(py + (tmp / "b.yaml"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("format") != std::string::npos);
}

TEST_CASE("make_index: the index links the reference's calibration report and its verdict",
          "[nightly][unit]") {
  TempDir tmp("nightly-index-ref");
  std::ofstream(tmp / "th.yaml") << kThresholds;
  auto rec = Record("2026-11-07", "s", 0.01);
  rec["reference"] = {{"dir", "/data/reference"},
                      {"sha256", "x"},
                      {"report", tmp / "ref/report.html"},
                      {"verdict", false},
                      {"verdict_reasons", 2}};
  const auto r = RunIndex(tmp.path(), "2026-11-07", {rec}, tmp / "th.yaml");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string html = ReadText(tmp / "index.html");
  CHECK(html.find("/data/reference: <span class='failed'>fails 2 check(s)</span>") !=
        std::string::npos);
  CHECK(html.find("<a href='ref/report.html'>calibration report</a>") != std::string::npos);
}

namespace {

// A record whose selfcal moved the yaw by `yaw_rad` and the common focal scale by `scale`.
nlohmann::json HealthRecord(const std::string& session, double yaw_rad, double scale,
                            bool accepted) {
  nlohmann::json r = Record("2026-11-07", session, yaw_rad * 180 / M_PI);
  r["accepted"] = accepted;
  r["health"] = {{"accepted", accepted},        {"baseline_m", 1.8},
                 {"yaw_change_rad", yaw_rad},   {"yaw_sigma_rad", 1e-4},
                 {"focal_scale_change", scale}, {"focal_scale_sigma", 0.001}};
  return r;
}

}  // namespace

TEST_CASE("make_index: the health alert when keeping the reference costs too much depth",
          "[nightly][unit]") {
  TempDir tmp("nightly-index-health");
  std::ofstream(tmp / "th.yaml") << "format: stereocal-nightly-thresholds/1\n"
                                    "require_accepted: false\n"
                                    "health: {range_m: 100, max_depth_error_m: 5.0}\n";
  // At 100 m: yaw part 100^2 * 0.001 / 1.8 = 5.556 m, focal part 100 * 0.002 = 0.2 m.
  const auto r = RunIndex(tmp.path(), "2026-11-07",
                          {HealthRecord("moved", 0.001, 0.002, true),
                           HealthRecord("steady", 0.0005, -0.002, true),  // 2.778 + 0.2 m
                           HealthRecord("refused", 0.001, 0.002, false)},
                          tmp / "th.yaml");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json alerts = ReadJson(tmp / "night.json")["alerts"];
  REQUIRE(alerts.size() == 1);
  CHECK(alerts[0]["session"] == "moved");
  CHECK(alerts[0]["kind"] == "health");
  CHECK(std::abs(alerts[0]["value"].get<double>() - (1e4 * 0.001 / 1.8 + 0.2)) < 1e-9);
  // The index shows each session's cost at the five ranges with its 1-sigma: 10 m for "moved":
  // 100 * 0.001 / 1.8 + 10 * 0.002 = 0.076 m, sigma hypot(100 * 1e-4 / 1.8, 10 * 0.001) = 0.011.
  const std::string index = ReadText(tmp / "index.html");
  CHECK(index.find("keep reference: depth error at 10/25/50/100/200 m [m]") != std::string::npos);
  CHECK(index.find("0.08&plusmn;0.01 / ") != std::string::npos);
  // A bad health limit is refused naming the key.
  std::ofstream(tmp / "bad.yaml") << "format: stereocal-nightly-thresholds/1\n"
                                     "health: {range_m: -1, max_depth_error_m: 5.0}\n";
  const auto bad = Run(std::string(STEREOCAL_PYTHON) + " " + SourcePath("report/make_index.py") +
                       " check-thresholds " + (tmp / "bad.yaml"));
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("health.range_m") != std::string::npos);
}
