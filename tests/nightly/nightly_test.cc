// `stereocal nightly` end to end on short simulated sessions (label `integration`): failures
// recorded, reruns idempotent, --jobs independent, trends and alerts; dry runs with the shipped
// profiles; bad inputs.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/calibration_io.h"
#include "selfcal/rig_state.h"
#include "tests/eval/synthetic_session.h"
#include "tests/nightly/nightly_util.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::test;
namespace fs = std::filesystem;

namespace {

// Short runs: 6 stereo pairs per session, 1 evaluated pair per calibration.
const std::string kFast =
    " --config eval_frames=1 --config 'threads={\"selfcal\": 1, \"eval\": 1}'";

std::vector<nlohmann::json> History(const std::string& path) {
  std::vector<nlohmann::json> rows;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) rows.push_back(nlohmann::json::parse(line));
  return rows;
}

// summary.json without what legitimately differs between two runs (timings, absolute paths).
nlohmann::json Comparable(const std::string& path) {
  nlohmann::json s = ReadJson(path);
  s.erase("timings");
  s.erase("session_dir");
  // Wall-clock figures differ from run to run: the eval's own timings and each calibration's
  // timings_s, which summary.json carries as calibration_timings.
  for (auto& [name, c] : s["calibrations"].items()) {
    c.erase("dir");
    c.erase("calibration_timings");
  }
  return s;
}

}  // namespace

TEST_CASE(
    "nightly: a broken session is listed, a rerun does nothing, --jobs 1 equals --jobs 2, "
    "a second night trends and alerts",
    "[nightly][integration]") {
  TempDir tmp("nightly");
  MakeReference(tmp / "reference");
  const std::string day = tmp / "day1", html_name = "<img src=x onerror=alert(1)>";
  SimulateSea(day + "/s2-a", "s2-facade");
  REQUIRE(Run("cp -al " + day + "/s2-a '" + day + "/" + html_name + "' && cp -al " + day +
              "/s2-a " + day + "/broken && rm -r " + day + "/broken/nav0")
              .exit_code == 0);
  const std::string base =
      "nightly --sessions " + day + " --reference " + (tmp / "reference") + kFast;

  // Night 1, two jobs at once: the broken session fails (exit 1), the others go on.
  auto r = RunCli(base + " --out " + (tmp / "out") + " --night 2026-12-01 --jobs 2");
  INFO(r.output);
  REQUIRE(r.exit_code == 1);
  CHECK(r.output.find("FAILED broken (selfcal)") != std::string::npos);
  const std::string n1 = tmp / "out/nights/2026-12-01";
  const nlohmann::json night = ReadJson(n1 + "/night.json");
  REQUIRE(night["sessions"].size() == 3);
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& s : night["sessions"]) by_name[s["session"]] = s;
  CHECK(by_name.at("broken")["status"] == "failed");
  CHECK(by_name.at("broken")["exit_code"] == 2);
  CHECK(by_name.at("broken")["error"].get<std::string>().find("nav0") != std::string::npos);
  CHECK(by_name.at("s2-a")["status"] == "ok");
  CHECK(by_name.at(html_name)["status"] == "ok");
  // The index lists all three, the broken one with its error, and escapes the HTML-like name.
  const std::string index = ReadText(tmp / "out/index.html");
  CHECK(index.find("has no navigation (nav0/data.csv)") != std::string::npos);
  CHECK(index.find("&lt;img src=x onerror=alert(1)&gt;") != std::string::npos);
  CHECK(index.find("<img src=x") == std::string::npos);
  CHECK(index.find("s2-a") != std::string::npos);
  const std::string report = ReadText(n1 + "/" + html_name + "/report/report.html");
  CHECK(report.find("<img src=x") == std::string::npos);

  // The metrics: the rig change of the simulator's truth against the reference must be the
  // scenario's perturbation (right camera +0.05 deg inwards, right focal x1.003), and the
  // selfcal change must equal what the C++ rig decomposition (RigState) gives for the CALDIRs.
  const nlohmann::json rec = ReadJson(n1 + "/s2-a/record.json");
  const nlohmann::json& m = rec["metrics"];
  CHECK(std::abs(std::abs(m["truth_yaw_change_deg"].get<double>()) - 0.05) < 1e-6);
  CHECK(std::abs(m["truth_focal_change_right_pct"].get<double>() - 0.3) < 1e-6);
  CHECK(std::abs(m["truth_focal_change_left_pct"].get<double>()) < 1e-9);
  const auto ref = selfcal::RigState::FromRig(ReadCalDir(tmp / "reference").rig);
  const auto sc = selfcal::RigState::FromRig(ReadCalDir(n1 + "/s2-a/selfcal/caldir").rig);
  CHECK(std::abs(m["yaw_change_deg"].get<double>() -
                 (sc.rotation[selfcal::kYaw] - ref.rotation[selfcal::kYaw]) * selfcal::kRadToDeg) <
        1e-9);
  CHECK(std::abs(m["pitch_change_deg"].get<double>() -
                 (sc.rotation[selfcal::kPitch] - ref.rotation[selfcal::kPitch]) *
                     selfcal::kRadToDeg) < 1e-9);
  const nlohmann::json summary = ReadJson(n1 + "/s2-a/eval/out/summary.json");
  CHECK(m["rect_median_abs_dy_px.selfcal"] ==
        summary["calibrations"]["selfcal"]["rectification"]["median_abs_dy_px"]);

  auto hist = History(tmp / "out/history.jsonl");
  REQUIRE(hist.size() == 3);
  const std::string hist_bytes = ReadText(tmp / "out/history.jsonl");

  // Rerun of the same night: Snakemake has nothing to do; the history is unchanged.
  r = RunCli(base + " --out " + (tmp / "out") + " --night 2026-12-01 --jobs 2");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("Nothing to be done") != std::string::npos);
  CHECK(ReadText(tmp / "out/history.jsonl") == hist_bytes);

  // One job at a time gives the same summaries and records.
  r = RunCli(base + " --out " + (tmp / "out1") + " --night 2026-12-01 --jobs 1");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  for (const std::string& s : {std::string("s2-a"), html_name}) {
    CHECK(Comparable(n1 + "/" + s + "/eval/out/summary.json") ==
          Comparable(tmp / "out1/nights/2026-12-01/" + s + "/eval/out/summary.json"));
    CHECK(ReadJson(n1 + "/" + s + "/record.json")["metrics"] ==
          ReadJson(tmp / "out1/nights/2026-12-01/" + s + "/record.json")["metrics"]);
  }

  // Night 2: s2-a again and a session whose right camera turned 0.5 deg: it is appended, the
  // trend is drawn, and the rig change alerts (exit 3) naming the session.
  const std::string day2 = tmp / "day2";
  REQUIRE(Run("mkdir -p " + day2 + " && cp -al " + day + "/s2-a " + day2 + "/s2-a").exit_code == 0);
  SimulateSea(day2 + "/knocked", "", 0.5);
  r = RunCli("nightly --sessions " + day2 + " --reference " + (tmp / "reference") + kFast +
             " --out " + (tmp / "out") + " --night 2026-12-02 --jobs 2");
  INFO(r.output);
  CHECK(r.exit_code == 3);
  CHECK(r.output.find("ALERT knocked: |yaw_change_deg|") != std::string::npos);
  // s2-a is the same session as night 1: no threshold or trend alert on its figures. (On these
  // few frames selfcal's do-no-harm test may refuse its estimate; require_accepted reports that.)
  {
    std::istringstream lines(r.output);
    std::string line;
    while (std::getline(lines, line))
      if (line.find("ALERT s2-a") != std::string::npos)
        CHECK(line.find("did not accept its calibration") != std::string::npos);
  }
  hist = History(tmp / "out/history.jsonl");
  CHECK(hist.size() == 5);
  std::set<std::pair<std::string, std::string>> keys;
  for (const auto& h : hist)
    keys.insert({h["night"].get<std::string>(), h["session"].get<std::string>()});
  CHECK(keys.size() == 5);
  const std::string index2 = ReadText(tmp / "out/index.html");
  const size_t alerts_at = index2.find("Alerts, night 2026-12-02");
  REQUIRE(alerts_at != std::string::npos);
  CHECK(index2.find("knocked", alerts_at) < index2.find("Sessions of night"));
  CHECK(index2.find("Night 2026-12-01") != std::string::npos);  // the earlier night's table
  CHECK(index2.find("alt=\"trend of yaw_change_deg\"") != std::string::npos);
}

TEST_CASE("nightly: dry runs with the Slurm and Kubernetes profiles list the jobs offline",
          "[nightly][integration]") {
  TempDir tmp("nightly-dry");
  // The Kubernetes profile maps every path into its bucket, so the inputs live inside OUT.
  const std::string out = tmp / "out";
  WriteCalDir(out + "/reference", PerturbedCalibration(SyntheticTruthRig()), false);
  for (const char* s : {"a", "b"}) {
    fs::create_directories(out + "/sessions/" + s);
    std::ofstream(out + "/sessions/" + s + "/session.yaml") << "format: stereocal-session/1\n";
  }
  for (const char* profile : {"slurm", "kubernetes"}) {
    INFO(profile);
    const auto r =
        RunCli("nightly --sessions " + out + "/sessions --reference " + out + "/reference --out " +
               out + " --night 2026-12-03 --dry-run --profile " + profile);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(JobCount(r.output, "selfcal") == 2);
    CHECK(JobCount(r.output, "eval") == 2);
    CHECK(JobCount(r.output, "report") == 2);
    CHECK(JobCount(r.output, "index") == 1);
    CHECK(r.output.find("This was a dry-run") != std::string::npos);
    CHECK(!fs::exists(out + "/index.html"));
    CHECK(!fs::exists(out + "/nights/2026-12-03/a"));
  }
}

TEST_CASE("nightly: bad inputs exit 2 naming the path", "[nightly][integration]") {
  TempDir tmp("nightly-bad");
  WriteCalDir(tmp / "ref", PerturbedCalibration(SyntheticTruthRig()), false);
  fs::create_directories(tmp / "sessions/s");
  std::ofstream(tmp / "sessions/s/session.yaml") << "format: stereocal-session/1\n";
  fs::create_directories(tmp / "empty");
  fs::create_directories(tmp / "notsessions/photos");
  fs::create_directories(tmp / "ref-half");
  fs::copy_file(tmp / "ref/left.cameramodel", tmp / "ref-half/left.cameramodel");
  std::ofstream(tmp / "file") << "x";
  fs::create_directories(tmp / "userdir");
  std::ofstream(tmp / "userdir/notes.txt") << "mine";
  std::ofstream(tmp / "bad-thresholds.yaml")
      << "format: stereocal-nightly-thresholds/1\nlimits: {yaw_change_deg: -1}\n";
  auto cmd = [&](const std::string& sessions, const std::string& ref, const std::string& out,
                 const std::string& extra = "") {
    return RunCli("nightly --sessions " + sessions + " --reference " + ref + " --out " + out +
                  " --night 2026-12-04 --dry-run " + extra);
  };
  struct Case {
    std::string what;
    CommandResult r;
    std::string names;
  };
  const std::vector<Case> cases = {
      {"empty sessions folder", cmd(tmp / "empty", tmp / "ref", tmp / "o1"),
       (tmp / "empty") + ": is empty"},
      {"not a folder of sessions", cmd(tmp / "notsessions", tmp / "ref", tmp / "o2"),
       (tmp / "notsessions") + ": is not a folder of sessions"},
      {"sessions is a file", cmd(tmp / "file", tmp / "ref", tmp / "o3"),
       (tmp / "file") + ": is not a folder"},
      {"reference missing right.cameramodel", cmd(tmp / "sessions", tmp / "ref-half", tmp / "o4"),
       (tmp / "ref-half/right.cameramodel") + ": missing"},
      {"output cannot be created", cmd(tmp / "sessions", tmp / "ref", tmp / "file/out"),
       (tmp / "file/out") + ": cannot create"},
      {"output holds the user's files", cmd(tmp / "sessions", tmp / "ref", tmp / "userdir"),
       (tmp / "userdir") + ": exists, is not empty"},
      {"thresholds invalid",
       cmd(tmp / "sessions", tmp / "ref", tmp / "o5",
           "--thresholds " + (tmp / "bad-thresholds.yaml")),
       "limits.yaw_change_deg"},
      {"night not a date",
       RunCli("nightly --sessions " + (tmp / "sessions") + " --reference " + (tmp / "ref") +
              " --out " + (tmp / "o6") + " --night 2026-02-30 --dry-run"),
       "--night '2026-02-30': expected a date"},
      {"profile unknown", cmd(tmp / "sessions", tmp / "ref", tmp / "o7", "--profile nosuch"),
       "nosuch: not a Snakemake profile"},
      {"workflow venv missing",
       Run("STEREOCAL_SNAKEMAKE=" + (tmp / "no-venv/snakemake") + " " + STEREOCAL_CLI +
           " nightly --sessions " + (tmp / "sessions") + " --reference " + (tmp / "ref") +
           " --out " + (tmp / "o8")),
       "run tools/setup.sh"},
  };
  for (const auto& c : cases) {
    INFO(c.what << "\n" << c.r.output);
    CHECK(c.r.exit_code == 2);
    CHECK(c.r.output.find(c.names) != std::string::npos);
  }
  CHECK(ReadText(tmp / "userdir/notes.txt") == "mine");
}
