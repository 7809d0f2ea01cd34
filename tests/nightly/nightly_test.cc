// `stereocal nightly` end to end on short simulated sessions (label `integration`): the method
// per session, failures recorded, reruns idempotent, --jobs independent, trends and alerts; dry
// runs with the shipped profiles; bad inputs; and (CTest `nightly_slurm`) a night on a real
// single-node Slurm cluster.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "core/calibration_io.h"
#include "selfcal/rig_state.h"
#include "tests/core/kitti_fixture.h"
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

// summary.json without what legitimately differs between two runs (timings, absolute paths) and
// without the calibrations other than `keep`.
nlohmann::json Comparable(const std::string& path, const std::set<std::string>& keep) {
  nlohmann::json s = ReadJson(path);
  s.erase("timings");
  s.erase("session_dir");
  s.erase("closer_to_truth");  // compares the calibrations with each other, so depends on `keep`
  nlohmann::json cals = nlohmann::json::object();
  // Wall-clock figures differ from run to run: the eval's own timings and each calibration's
  // timings_s, which summary.json carries as calibration_timings.
  for (auto& [name, c] : s["calibrations"].items()) {
    if (!keep.count(name)) continue;
    c.erase("dir");
    c.erase("calibration_timings");
    cals[name] = c;
  }
  s["calibrations"] = cals;
  nlohmann::json health = nlohmann::json::object();
  for (const auto& [name, h] : s.value("health", nlohmann::json::object()).items())
    if (keep.count(name)) health[name] = h;
  s["health"] = health;
  return s;
}

// The metrics of a record without those of the calibration `drop` (its rig change and eval
// figures).
nlohmann::json MetricsWithout(const nlohmann::json& record, const std::string& drop) {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : record["metrics"].items())
    if (k.rfind(drop + "_", 0) != 0 && k.find("." + drop) == std::string::npos) m[k] = v;
  return m;
}

double YawChangeDeg(const std::string& caldir, const std::string& reference) {
  const auto ref = selfcal::RigState::FromRig(ReadCalDir(reference).rig);
  const auto sc = selfcal::RigState::FromRig(ReadCalDir(caldir).rig);
  return (sc.rotation[selfcal::kYaw] - ref.rotation[selfcal::kYaw]) * selfcal::kRadToDeg;
}

// The folders of the flow test.
struct Flow {
  std::string tmp, reference, n1, n2, html_name;
};

// Night 1's sessions: statuses, which method ran, the index and the report of the HTML-named one.
void CheckNight1(const Flow& f, size_t sessions) {
  const std::string &n1 = f.n1, &html_name = f.html_name;
  const nlohmann::json night = ReadJson(n1 + "/night.json");
  REQUIRE(night["sessions"].size() == sessions);
  std::map<std::string, nlohmann::json> by_name;
  for (const auto& s : night["sessions"]) by_name[s["session"]] = s;
  CHECK(by_name.at("broken")["status"] == "failed");
  CHECK(by_name.at("broken")["exit_code"] == 2);
  CHECK(by_name.at("broken")["error"].get<std::string>().find("session.yaml") != std::string::npos);
  CHECK(by_name.at("s2-a")["status"] == "ok");
  CHECK(by_name.at(html_name)["status"] == "ok");
  // Which method ran is what selfcal itself wrote into each calibration.json.
  const auto method_of = [](const std::string& caldir) {
    return ReadJson(caldir + "/calibration.json")["method"].get<std::string>();
  };
  CHECK(method_of(n1 + "/s2-a/selfcal/caldir") == "sre");
  CHECK(method_of(n1 + "/s2-a/selfcal-epipolar/caldir") == "epipolar");
  CHECK(method_of(n1 + "/" + html_name + "/selfcal/caldir") == "epipolar");
  CHECK(!fs::exists(n1 + "/" + html_name + "/selfcal-epipolar"));
  const nlohmann::json rec_html = ReadJson(n1 + "/" + html_name + "/record.json");
  CHECK(rec_html["method"] == "epipolar");
  CHECK(std::abs(rec_html["metrics"]["yaw_change_deg"].get<double>() -
                 YawChangeDeg(n1 + "/" + html_name + "/selfcal/caldir", f.reference)) < 1e-9);
  // The index lists all three, the broken one with its error, the session without navigation
  // as ok, and escapes the HTML-like name.
  const std::string index = ReadText(f.tmp + "/out/index.html");
  CHECK(index.find("has no navigation") == std::string::npos);
  CHECK(index.find("failed in selfcal") != std::string::npos);
  CHECK(index.find("&lt;img src=x onerror=alert(1)&gt;") != std::string::npos);
  CHECK(index.find("<img src=x") == std::string::npos);
  CHECK(index.find("s2-a") != std::string::npos);
  const std::string report = ReadText(n1 + "/" + html_name + "/report/report.html");
  CHECK(report.find("<img src=x") == std::string::npos);
}

// Both methods side by side: the record, the eval and the index carry the epipolar one too; the
// figures against the simulator's truth and the C++ rig decomposition.
void CheckBothMethods(const Flow& f, const nlohmann::json& rec) {
  const std::string& n1 = f.n1;
  const std::string index = ReadText(f.tmp + "/out/index.html");
  const nlohmann::json& m = rec["metrics"];
  CHECK(rec["method"] == "sre");
  CHECK(rec["compared"].contains("epipolar"));
  CHECK(std::abs(m["epipolar_yaw_change_deg"].get<double>() -
                 YawChangeDeg(n1 + "/s2-a/selfcal-epipolar/caldir", f.reference)) < 1e-9);
  const nlohmann::json summary = ReadJson(n1 + "/s2-a/eval/out/summary.json");
  REQUIRE(summary["calibrations"].contains("epipolar"));
  CHECK(m["rect_median_abs_dy_px.epipolar"] ==
        summary["calibrations"]["epipolar"]["rectification"]["median_abs_dy_px"]);
  CHECK(index.find("epipolar yaw change [deg]") != std::string::npos);
  CHECK(index.find("sre + epipolar") != std::string::npos);
  CHECK(index.find("rect. median |dy| epipolar [px]") != std::string::npos);

  // The metrics: the rig change of the simulator's truth against the reference must be the
  // scenario's perturbation (right camera +0.05 deg inwards, right focal x1.003), and the
  // selfcal change must equal what the C++ rig decomposition (RigState) gives for the CALDIRs.
  CHECK(std::abs(std::abs(m["truth_yaw_change_deg"].get<double>()) - 0.05) < 1e-6);
  CHECK(std::abs(m["truth_focal_change_right_pct"].get<double>() - 0.3) < 1e-6);
  CHECK(std::abs(m["truth_focal_change_left_pct"].get<double>()) < 1e-9);
  const auto ref = selfcal::RigState::FromRig(ReadCalDir(f.reference).rig);
  const auto sc = selfcal::RigState::FromRig(ReadCalDir(n1 + "/s2-a/selfcal/caldir").rig);
  CHECK(std::abs(m["yaw_change_deg"].get<double>() -
                 YawChangeDeg(n1 + "/s2-a/selfcal/caldir", f.reference)) < 1e-9);
  CHECK(std::abs(m["pitch_change_deg"].get<double>() -
                 (sc.rotation[selfcal::kPitch] - ref.rotation[selfcal::kPitch]) *
                     selfcal::kRadToDeg) < 1e-9);
  CHECK(m["rect_median_abs_dy_px.selfcal"] ==
        summary["calibrations"]["selfcal"]["rectification"]["median_abs_dy_px"]);
}

// The health: what keeping the reference costs in depth at 100 m, from the C++ rig
// decomposition, the reference's own baseline and focal lengths: Z^2 |dyaw| / B and Z |common
// focal change|, with selfcal's yaw 1-sigma.
void CheckHealth(const Flow& f, const nlohmann::json& rec) {
  const std::string caldir = f.n1 + "/s2-a/selfcal/caldir";
  const nlohmann::json& health = rec["health"];
  REQUIRE(health.is_object());
  const StereoRig reference_rig = ReadCalDir(f.reference).rig;
  const StereoRig selfcal_rig = ReadCalDir(caldir).rig;
  const double dyaw = std::abs(YawChangeDeg(caldir, f.reference)) / selfcal::kRadToDeg;
  CHECK(health["ranges_m"][3] == 100);
  CHECK(std::abs(health["depth_error_yaw_m"][3].get<double>() /
                     (100.0 * 100.0 * dyaw / reference_rig.Baseline()) -
                 1) < 1e-3);
  const auto mean_f = [](const CameraModel& c) { return (c.fx() + c.fy()) / 2; };
  const double common_scale = (mean_f(selfcal_rig.left) / mean_f(reference_rig.left) +
                               mean_f(selfcal_rig.right) / mean_f(reference_rig.right)) /
                                  2 -
                              1;
  CHECK(std::abs(health["depth_error_focal_m"][3].get<double>() - 100 * std::abs(common_scale)) <
        1e-6);
  const nlohmann::json state = ReadJson(caldir + "/calibration.json")["state"];
  const auto& names = state["names"];
  const size_t yaw_at = std::find(names.begin(), names.end(), "yaw") - names.begin();
  CHECK(health["yaw_sigma_rad"] == state["sigma"][yaw_at]);
  // eval's summary.json carries the same health (validated against its schema), and the session
  // report shows it.
  const std::string summary = f.n1 + "/s2-a/eval/out/summary.json";
  const auto v = ValidateJson("summary", summary);
  INFO(v.output);
  CHECK(v.exit_code == 0);
  CHECK(ReadJson(summary)["health"]["selfcal"] == health);
  CHECK(ReadText(f.n1 + "/s2-a/report/report.html")
            .find("Health: what keeping the reference costs in depth") != std::string::npos);
}

// Raw recordings beside the session folders of night 1 (docs/nightly.md "Inputs"): a KITTI raw
// drive with its calib_*.txt one level up (the day's folder, KITTI's own layout), the same drive
// without oxts/ (its import fails), and, where the venv with rosbags is there, a ROS1 bag of the
// reference's own rig (s2-a exported by `stereocal export-bag`, its mapping beside it), which goes
// through every rule like a session folder. Returns whether the bag is in.
const char* const kKittiDrive = "2011_09_26_drive_0001_sync";
bool AddRawRecordings(const std::string& day) {
  const std::string drive = kitti_fixture::WriteDrive(day);
  REQUIRE(Run("cp -r " + drive + " " + day + "/kitti-no-oxts").exit_code == 0);
  fs::remove_all(day + "/kitti-no-oxts/oxts");
  const std::string python = SourcePath(".venv") + "/bin/python";
  if (!fs::exists(python)) {
    WARN("no ROS bag in the night: " << python << " is missing (tools/setup.sh)");
    return false;
  }
  const auto r = RunCli("export-bag --quiet --session " + day + "/s2-a --out " + day + "/bag.bag");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return true;
}

// Each raw recording's record: the drive and the bag imported (their session folders hold what
// the importers wrote); the bag of the reference's rig is self-calibrated, evaluated and reported
// like s2-a; the tiny drive then fails in selfcal on its image size (a drive needs its own
// reference), the drive without oxts/ failed in import with the importer's message naming the
// folder.
void CheckRawRecordings(const Flow& f, bool with_bag) {
  std::vector<std::string> imported = {kKittiDrive};
  if (with_bag) imported.push_back("bag");
  for (const auto& name : imported) {
    INFO(name);
    const nlohmann::json rec = ReadJson(f.n1 + "/" + name + "/record.json");
    CHECK(rec["input"] == (name == "bag" ? "bag" : "kitti"));
    CHECK(rec["steps"]["import"]["status"] == "ok");
    CHECK(rec["failed_step"] != "import");
    CHECK(fs::exists(f.n1 + "/" + name + "/session/session.yaml"));
    CHECK(fs::exists(f.n1 + "/" + name + "/session/nav0/data.csv"));
  }
  const nlohmann::json broken = ReadJson(f.n1 + "/kitti-no-oxts/record.json");
  CHECK(broken["status"] == "failed");
  CHECK(broken["failed_step"] == "import");
  CHECK(broken["exit_code"] == 2);
  CHECK(broken["error"].get<std::string>().find("oxts") != std::string::npos);
  CHECK(broken["steps"]["selfcal"]["status"] == "skipped");
  CHECK(broken["steps"]["eval"]["status"] == "skipped");
  const std::string index = ReadText(f.tmp + "/out/index.html");
  CHECK(index.find("kitti-no-oxts</b>: session failed in import") != std::string::npos);
  CHECK(index.find("kitti-no-oxts<br><small>(KITTI drive)</small>") != std::string::npos);
  CHECK(ReadJson(f.n1 + "/s2-a/record.json")["input"] == "session");
  if (with_bag) {
    const nlohmann::json bag = ReadJson(f.n1 + "/bag/record.json");
    CHECK(bag["status"] == "ok");
    CHECK(bag["method"] == "sre");
    CHECK(bag["steps"]["report"]["status"] == "ok");
    CHECK(index.find("bag<br><small>(ROS bag)</small>") != std::string::npos);
  }
  const nlohmann::json drive = ReadJson(f.n1 + "/" + kKittiDrive + "/record.json");
  CHECK(drive["failed_step"] == "selfcal");
  CHECK(drive["error"].get<std::string>().find("images") != std::string::npos);
}

// Night 2's alerts, history and index.
void CheckNight2(const Flow& f, const CommandResult& r, size_t history_lines) {
  // s2-a is the same session as night 1: no threshold or trend alert on its figures. (On these
  // few frames selfcal's do-no-harm test may refuse its estimate; require_accepted reports that.)
  {
    std::istringstream lines(r.output);
    std::string line;
    while (std::getline(lines, line))
      if (line.find("ALERT s2-a") != std::string::npos)
        CHECK(line.find("did not accept its calibration") != std::string::npos);
  }
  const auto hist = History(f.tmp + "/out/history.jsonl");
  CHECK(hist.size() == history_lines);
  std::set<std::pair<std::string, std::string>> keys;
  for (const auto& h : hist)
    keys.insert({h["night"].get<std::string>(), h["session"].get<std::string>()});
  CHECK(keys.size() == history_lines);
  const std::string index2 = ReadText(f.tmp + "/out/index.html");
  const size_t alerts_at = index2.find("Alerts, night 2026-12-02");
  REQUIRE(alerts_at != std::string::npos);
  CHECK(index2.find("knocked", alerts_at) < index2.find("Sessions of night"));
  CHECK(index2.find("Night 2026-12-01") != std::string::npos);  // the earlier night's table
  CHECK(index2.find("alt=\"trend of yaw_change_deg\"") != std::string::npos);
}

// Every record (a history line) matches docs/schemas/nightly-record.schema.json.
void CheckRecordSchema(const std::string& nights, int expected) {
  int records = 0;
  for (const auto& e : fs::recursive_directory_iterator(nights))
    if (e.path().filename() == "record.json") {
      const auto v = ValidateJson("nightly-record", e.path().string());
      INFO(v.output);
      CHECK(v.exit_code == 0);
      ++records;
    }
  CHECK(records == expected);
}

}  // namespace

// One flow shares its sessions between the checks (simulating and self-calibrating dominate):
// night 1 runs both methods (SRE where there is navigation, the epipolar method everywhere) on
// a session, a session without navigation and a broken folder, two jobs at once; its rerun does
// nothing; night 2 (the default method, one job at a time) gets the same session again, so its
// figures must equal night 1's, and a knocked camera, which alerts.
TEST_CASE(
    "nightly: both methods side by side, a session without navigation gets the epipolar method, "
    "a broken session is listed, a rerun does nothing, --jobs 1 equals --jobs 2, a second night "
    "trends and alerts",
    "[nightly][integration]") {
  TempDir tmp("nightly");
  const Flow f{tmp.path(), tmp / "reference", tmp / "out/nights/2026-12-01",
               tmp / "out/nights/2026-12-02", "<img src=x onerror=alert(1)>"};
  const std::string day = tmp / "day1";
  MakeReferenceAndDay(f.reference, day, f.html_name);
  const bool with_bag = AddRawRecordings(day);
  const size_t night1_sessions = with_bag ? 6 : 5;
  // Night 2's knocked session renders while night 1 runs (its truth/ is not needed: the alert
  // comes from selfcal's rig change against the reference).
  const std::string day2 = tmp / "day2";
  fs::create_directories(day2);
  const std::string knocked_simulation = SeaSimulation(day2 + "/knocked", 0.5);
  auto knocked = std::async(std::launch::async, [&] { return RunCli(knocked_simulation); });
  const std::string base = "nightly --sessions " + day + " --reference " + f.reference + kFast;

  // Night 1, two jobs at once: the broken session fails (exit 1), the others go on; the session
  // without navigation is self-calibrated with the epipolar method and is not a failure.
  const std::string both = " --config method=both";
  auto r = RunCli(base + both + " --out " + (tmp / "out") + " --night 2026-12-01 --jobs 2");
  INFO(r.output);
  REQUIRE(r.exit_code == 1);
  CHECK(r.output.find("FAILED broken (selfcal)") != std::string::npos);
  CHECK(r.output.find("FAILED <img") == std::string::npos);
  CheckNight1(f, night1_sessions);
  const nlohmann::json rec = ReadJson(f.n1 + "/s2-a/record.json");
  CheckBothMethods(f, rec);
  CheckHealth(f, rec);
  CheckRawRecordings(f, with_bag);
  CHECK(r.output.find("FAILED kitti-no-oxts (import)") != std::string::npos);
  auto hist = History(tmp / "out/history.jsonl");
  REQUIRE(hist.size() == night1_sessions);
  for (const auto& h : hist)
    if (h["session"] == "s2-a") CHECK(h["metrics"].contains("epipolar_yaw_change_deg"));
  const std::string hist_bytes = ReadText(tmp / "out/history.jsonl");

  // Rerun of the same night: Snakemake has nothing to do; the history is unchanged.
  r = RunCli(base + both + " --out " + (tmp / "out") + " --night 2026-12-01 --jobs 2");
  INFO(r.output);
  CHECK(r.exit_code == 1);
  CHECK(r.output.find("Nothing to be done") != std::string::npos);
  CHECK(ReadText(tmp / "out/history.jsonl") == hist_bytes);

  // Night 2, default method, one job at a time: s2-a again and a session whose right camera
  // turned 0.5 deg: it is appended, the trend is drawn, and the rig change alerts (exit 3)
  // naming the session.
  const CommandResult simulated = knocked.get();
  INFO(simulated.output);
  REQUIRE(simulated.exit_code == 0);
  fs::remove_all(day2 + "/knocked/truth");
  REQUIRE(Run("cp -al " + day + "/s2-a " + day2 + "/s2-a").exit_code == 0);
  r = RunCli("nightly --sessions " + day2 + " --reference " + f.reference + kFast + " --out " +
             (tmp / "out") + " --night 2026-12-02 --jobs 1");
  INFO(r.output);
  CHECK(r.exit_code == 3);
  CHECK(r.output.find("ALERT knocked: |yaw_change_deg|") != std::string::npos);
  // One job at a time gives night 1's summary and figures for the same session (without the
  // epipolar calibration night 1 added).
  CHECK(Comparable(f.n1 + "/s2-a/eval/out/summary.json", {"reference", "selfcal", "truth"}) ==
        Comparable(f.n2 + "/s2-a/eval/out/summary.json", {"reference", "selfcal", "truth"}));
  const nlohmann::json rec2 = ReadJson(f.n2 + "/s2-a/record.json");
  CHECK(MetricsWithout(rec, "epipolar") == rec2["metrics"]);
  CHECK(rec2["compared"].empty());
  CheckNight2(f, r, night1_sessions + 2);
  CheckRecordSchema(tmp / "out/nights", static_cast<int>(night1_sessions) + 2);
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
  // A day of raw recordings only: a ROS bag file with its mapping beside it and a KITTI-layout
  // folder are sessions (named after the bag's stem and the folder), each imported first; the
  // mapping is not a session.
  const std::string raw = tmp / "raw";
  fs::create_directories(raw + "/drive/oxts");
  fs::create_directories(raw + "/drive/image_00");
  std::ofstream(raw + "/harbour.bag") << "not read in a dry run";
  std::ofstream(raw + "/harbour.bag.mapping.yaml") << "format: stereocal-bag-mapping/1\n";
  const auto r = RunCli("nightly --sessions " + raw + " --reference " + out + "/reference --out " +
                        (tmp / "raw-out") + " --night 2026-12-03 --dry-run");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK(JobCount(r.output, "import") == 2);
  CHECK(JobCount(r.output, "selfcal") == 2);
  CHECK(r.output.find("--bag " + raw + "/harbour.bag --mapping " + raw +
                      "/harbour.bag.mapping.yaml") != std::string::npos);
  CHECK(r.output.find("import-kitti --drive " + raw + "/drive") != std::string::npos);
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
      {"method unknown", cmd(tmp / "sessions", tmp / "ref", tmp / "o9", "--config method=fancy"),
       "--config method=fancy: expected auto, sre, epipolar or both"},
      {"report_dir is nightly's own",
       cmd(tmp / "sessions", tmp / "ref", tmp / "o10", "--config report_dir=/tmp"),
       "report_dir is set by nightly's own options"},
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

namespace {

// `sacct -c` rows (Slurm's job completion records) by job id: name, state, CPUs, elapsed.
std::map<std::string, std::vector<std::string>> SacctRows() {
  const auto r = Run("sacct -c -n -P -o JobID,JobName,State,NCPUS,Elapsed");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, '|');) f.push_back(x);
    if (f.size() == 5) rows[f[0]] = f;
  }
  return rows;
}

// KEY=VALUE of `scontrol show job -o ID` (one line per job).
std::string JobField(const std::string& job_line, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(job_line, m, std::regex("(^| )" + key + "=([^ ]*)"))) return "";
  return m[2];
}

// a == b, numbers to a relative 1e-12 (selfcal's covariance may differ in the last bit between
// two runs of the same input: its solver's parallel reductions).
bool JsonNear(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::abs(x - y) <= 1e-12 * std::max(std::abs(x), std::abs(y));
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      if (!b.contains(it.key()) || !JsonNear(it.value(), b.at(it.key()))) return false;
    return true;
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (!JsonNear(a[i], b[i])) return false;
    return true;
  }
  return a == b;
}

// history.jsonl without the steps' wall times (the only figures that differ between runs).
std::vector<nlohmann::json> HistoryWithoutTimes(const std::string& path) {
  std::vector<nlohmann::json> rows = History(path);
  for (auto& row : rows)
    for (auto& step : row.at("steps")) step.erase("seconds");
  return rows;
}

}  // namespace

// Run by tests/nightly/with_slurm.sh (CTest `nightly_slurm`), which starts a single-node Slurm
// cluster around it; hidden from the plain test list.
TEST_CASE("nightly on Slurm: every rule a Slurm job, the same history and index as locally",
          "[.][slurm]") {
  const char* slurm_dir = std::getenv("STEREOCAL_SLURM_DIR");
  if (!slurm_dir) FAIL("run through tests/nightly/with_slurm.sh (it starts the cluster)");
  TempDir tmp("nightly-slurm");
  const std::string day = tmp / "day";
  MakeReferenceAndDay(tmp / "reference", day, "no-nav");
  // The node has the machine's cores (2 here): selfcal asks for 2, eval for 1, in both runs.
  const std::string threads = " --config 'threads={\"selfcal\": 2, \"eval\": 1}'";
  const std::string base = "nightly --sessions " + day + " --reference " + (tmp / "reference") +
                           " --config eval_frames=1" + threads + " --night 2026-12-05";
  auto r = RunCli(base + " --out " + (tmp / "local") + " --jobs 2");
  INFO(r.output);
  REQUIRE(r.exit_code == 1);  // the broken session

  // The shipped profile with this cluster's sizes: threads the node has; status from squeue
  // (sacct needs slurmdbd for running jobs); short waits (one machine, no shared file system).
  std::string profile = ReadText(SourcePath("workflows/profiles/slurm/config.yaml"));
  const std::string before = profile;
  profile = std::regex_replace(profile, std::regex("selfcal: 4\n"), "selfcal: 2\n");
  profile = std::regex_replace(profile, std::regex("(selfcal_epipolar|eval): 4\n"), "$1: 1\n");
  profile = std::regex_replace(profile, std::regex("latency-wait: 60"), "latency-wait: 5");
  REQUIRE(profile != before);
  REQUIRE(profile.find(": 4\n") == std::string::npos);
  fs::create_directories(tmp / "profile");
  std::ofstream(tmp / "profile/config.yaml")
      << profile << "slurm-status-command: squeue\nslurm-init-seconds-before-status-checks: 2\n";
  r = RunCli(base + " --out " + (tmp / "slurm") + " --jobs 3 --profile " + (tmp / "profile"));
  INFO(r.output);
  REQUIRE(r.exit_code == 1);

  // Every selfcal, eval and report job went through Slurm and completed (a step's failure is
  // recorded in its status.json, not the job's state); record and index ran on the submit host.
  std::map<std::string, int> per_rule;
  std::set<std::string> job_names;
  for (const auto& [id, row] : SacctRows()) {
    job_names.insert(row[1]);
    INFO("job " << id << ": " << row[1] << " " << row[2]);
    const std::string job = Run("scontrol show job -o " + id).output;
    std::smatch rule;
    REQUIRE(std::regex_search(job, rule, std::regex("Comment=rule_([a-z_]+?)_wildcards_")));
    ++per_rule[rule[1]];
    CHECK(row[2] == "COMPLETED");
    const std::map<std::string, std::pair<std::string, std::string>> want = {
        {"selfcal", {"2", "2000M"}}, {"eval", {"1", "1000M"}}, {"report", {"1", "500M"}}};
    REQUIRE(want.count(rule[1]));
    CHECK(row[3] == want.at(rule[1]).first);
    CHECK(JobField(job, "MinMemoryNode") == want.at(rule[1]).second);
    CHECK(JobField(job, "JobName") == row[1]);
    WARN("slurm job " << id << " " << rule[1] << ": " << JobField(job, "Comment") << " elapsed "
                      << row[4]);
  }
  CHECK(per_rule == std::map<std::string, int>{{"eval", 3}, {"report", 3}, {"selfcal", 3}});
  CHECK(job_names.size() == 1);  // Snakemake names every job of a run by the run's id

  // The same history (but the wall times) and the same index as the local run.
  const auto local_history = HistoryWithoutTimes(tmp / "local/history.jsonl");
  const auto slurm_history = HistoryWithoutTimes(tmp / "slurm/history.jsonl");
  REQUIRE(local_history.size() == slurm_history.size());
  for (size_t i = 0; i < local_history.size(); ++i) {
    INFO(local_history[i].dump(1) << "\n" << slurm_history[i].dump(1));
    CHECK(JsonNear(local_history[i], slurm_history[i]));
  }
  CHECK(History(tmp / "slurm/history.jsonl").size() == 3);
  CHECK(ReadText(tmp / "local/index.html") == ReadText(tmp / "slurm/index.html"));
  for (const char* s : {"s2-a", "no-nav", "broken"})
    CHECK(ReadJson(tmp / "local/nights/2026-12-05/" + s + "/record.json")["status"] ==
          ReadJson(tmp / "slurm/nights/2026-12-05/" + s + "/record.json")["status"]);
}
