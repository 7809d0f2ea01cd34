// `stereocal regress` (label regression): the default suite passes against the committed baseline
// and its metrics equal numpy's on the same saved disparity; the gate fails (exit 3) on worse SGBM
// settings and on a 0.05 deg relative-yaw error; results do not depend on --jobs; bad input exits
// 2 naming the case and the key; record / better / --update semantics; eval's thresholds exit 3.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/calibration_io.h"
#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;

namespace {

struct RegressRun {
  int exit_code = -1;
  std::string log;      // stderr (and stdout when not JSON)
  nlohmann::json json;  // --json output, null when none
};

RegressRun Regress(const std::string& args, const test::TempDir& tmp, const std::string& tag) {
  const std::string json_path = tmp / (tag + ".stdout.json");
  // The subshell keeps stderr (the tables) out of the JSON file.
  const auto res = test::Run("(" + std::string(STEREOCAL_CLI) + " regress " + args + " --json > " +
                             json_path + ")");
  RegressRun r{res.exit_code, res.output, nullptr};
  std::ifstream f(json_path);
  std::stringstream text;
  text << f.rdbuf();
  if (!text.str().empty()) r.json = nlohmann::json::parse(text.str(), nullptr, false);
  return r;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string Middlebury(const std::string& file) {
  return test::SourcePath("tests/data/middlebury/" + file);
}

// A pair case of the Middlebury data with `sgbm` settings and extra lines.
std::string PairCase(const std::string& name, const std::string& scene, const std::string& l,
                     const std::string& r, const std::string& gt, int scale, int num_disparities,
                     const std::string& extra = "") {
  std::ostringstream s;
  s << "  - name: " << name << "\n    left: " << Middlebury(scene + "/" + l)
    << "\n    right: " << Middlebury(scene + "/" + r)
    << "\n    gt: " << Middlebury(scene + "/" + gt) << "\n    gt_scale: " << scale
    << "\n    border_px: 10\n"
    << "    sgbm: {min_disparity: 0, num_disparities: " << num_disparities
    << ", block_size: 5, p1: 200, p2: 800, uniqueness_ratio: 10, speckle_window: 100, "
       "speckle_range: 2, "
       "disp12_max_diff: 1, pre_filter_cap: 63, mode: sgbm}\n"
    << extra;
  return s.str();
}

std::string Tsukuba(const std::string& extra = "") {
  return PairCase("tsukuba", "tsukuba", "im3.png", "im4.png", "disp3.pgm", 16, 16, extra);
}
std::string Venus() { return PairCase("venus", "venus", "im2.png", "im6.png", "disp2.pgm", 8, 32); }

std::string CommittedBaseline() { return test::SourcePath("tests/baselines/disparity.json"); }

const nlohmann::json& CaseOf(const nlohmann::json& j, const std::string& name) {
  for (const auto& c : j["cases"])
    if (c["name"] == name) return c;
  FAIL("no case " << name);
  static nlohmann::json none;
  return none;
}

}  // namespace

TEST_CASE(
    "regress: the default suite passes against the committed baseline and every metric equals "
    "numpy's",
    "[regress][regression]") {
  test::TempDir tmp("regress-default");
  fs::copy_file(CommittedBaseline(), tmp / "baseline.json");
  const RegressRun r = Regress(
      "--baseline " + (tmp / "baseline.json") + " --jobs 2 --out " + (tmp / "out"), tmp, "run");
  INFO(r.log);
  REQUIRE(r.exit_code == 0);
  REQUIRE(r.json.is_object());
  CHECK(r.json["pass"] == true);
  for (const auto& c : r.json["cases"]) {
    INFO(c["name"]);
    CHECK(c["status"] == "pass");
  }
  CHECK(ReadText(tmp / "baseline.json") ==
        ReadText(CommittedBaseline()));  // a passing run writes nothing
  // Session cases carry every mask and the rectification / target figures.
  for (const char* name : {"s2-facade-truth", "s2-facade-reference", "traffic-approach-truth"}) {
    const auto& m = CaseOf(r.json, name)["metrics"];
    INFO(name);
    for (const char* mask : {"all", "textured", "target"}) CHECK(m.contains(mask));
    CHECK(m["all"].contains("median_abs_dy_px"));
    CHECK(m["all"].contains("target_depth_error_m"));
    CHECK(m["target"]["density_pct"].is_number());  // the target boat is in view
  }
  for (const char* name : {"tsukuba", "venus"}) {
    CHECK(CaseOf(r.json, name)["metrics"].size() == 1);  // all only: the data has no occlusion mask
    CHECK(CaseOf(r.json, name)["metrics"]["all"].size() == 13);
  }
  // Sea and sky dominate `all`. The ground truth is the true correspondence in the rectification
  // under test, so the onshore reference (off the sea rig by 0.05 deg relative yaw and 0.3 % focal)
  // shows in the rectification's |dy| and the target's depth, not as a disparity offset.
  const auto& truth = CaseOf(r.json, "s2-facade-truth")["metrics"];
  const auto& ref = CaseOf(r.json, "s2-facade-reference")["metrics"];
  CHECK(truth["textured"]["bad2_pct"].get<double>() < truth["all"]["bad2_pct"].get<double>() - 20);
  CHECK(ref["all"]["median_abs_dy_px"].get<double>() >
        truth["all"]["median_abs_dy_px"].get<double>() + 0.1);
  CHECK(ref["all"]["target_depth_error_m"].get<double>() >
        truth["all"]["target_depth_error_m"].get<double>() + 0.1);

  const auto py =
      test::Run(std::string(STEREOCAL_PYTHON) + " " +
                test::SourcePath("tests/eval/regress_metrics.py") + " " + (tmp / "out"));
  INFO(py.output);
  CHECK(py.exit_code == 0);
  const nlohmann::json pj = nlohmann::json::parse(py.output, nullptr, false);
  REQUIRE(pj.is_object());
  CHECK(pj["checked"].get<int>() >=
        2 * 13 + 3 * 3 * 13);  // every metric of every mask of every case

  const std::string html = ReadText(tmp / "out/index.html");
  CHECK(html.find("data:image/png;base64,") != std::string::npos);
  for (const char* name :
       {"tsukuba", "venus", "s2-facade-truth", "s2-facade-reference", "traffic-approach-truth"})
    CHECK(html.find(name) != std::string::npos);
  CHECK(fs::exists(tmp / "out/cases/venus/error.png"));
}

TEST_CASE("regress: --jobs 1 and --jobs 4 give the same numbers", "[regress][regression]") {
  test::TempDir tmp("regress-jobs");
  test::WriteFile(
      tmp / "suite.yaml",
      "cases:\n" + Tsukuba() + Venus() +
          "  - name: approach\n    session: {preset: traffic-approach, seed: 1, frames: 1}\n"
          "    calibration: truth\n");
  const RegressRun a =
      Regress("--suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "b.json") + " --jobs 1",
              tmp, "a");
  INFO(a.log);
  REQUIRE(a.exit_code == 0);
  CHECK(a.log.find("record mode") != std::string::npos);
  const RegressRun b =
      Regress("--suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "b.json") + " --jobs 4",
              tmp, "b");
  INFO(b.log);
  REQUIRE(b.exit_code == 0);
  REQUIRE(a.json["cases"].size() == 3);
  for (size_t i = 0; i < 3; ++i) {
    INFO(a.json["cases"][i]["name"]);
    CHECK(a.json["cases"][i]["metrics"] == b.json["cases"][i]["metrics"]);  // exactly equal
    CHECK(b.json["cases"][i]["status"] == "pass");
  }
}

TEST_CASE("regress: deliberately worse SGBM settings fail the gate (exit 3) naming the cases",
          "[regress][regression]") {
  test::TempDir tmp("regress-worse");
  fs::copy_file(CommittedBaseline(), tmp / "baseline.json");
  // Same cases as the default suite, with a 1 px block, almost no smoothness and no filtering.
  std::string suite = "cases:\n" + Tsukuba() + Venus();
  for (const char* from :
       {"block_size: 5, p1: 200, p2: 800, uniqueness_ratio: 10, speckle_window: 100"}) {
    size_t pos;
    while ((pos = suite.find(from)) != std::string::npos)
      suite.replace(pos, std::string(from).size(),
                    "block_size: 1, p1: 2, p2: 4, uniqueness_ratio: 0, speckle_window: 0");
  }
  test::WriteFile(tmp / "suite.yaml", suite);
  const RegressRun r = Regress(
      "--suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "baseline.json"), tmp, "run");
  INFO(r.log);
  CHECK(r.exit_code == 3);
  REQUIRE(r.json.is_object());
  CHECK(r.json["pass"] == false);
  std::set<std::string> worse_cases;
  for (const auto& w : r.json["worse"]) worse_cases.insert(w["case"].get<std::string>());
  CHECK(worse_cases == std::set<std::string>{"tsukuba", "venus"});
  CHECK(CaseOf(r.json, "tsukuba")["status"] == "worse");
  CHECK(r.log.find("WORSE") != std::string::npos);
  CHECK(r.log.find("metrics worse than the baseline in: tsukuba, venus") != std::string::npos);
  CHECK(ReadText(tmp / "baseline.json") == ReadText(CommittedBaseline()));
}

TEST_CASE(
    "regress: a calibration with a 0.05 deg relative-yaw error fails its session case (exit 3)",
    "[regress][regression]") {
  test::TempDir tmp("regress-yaw");
  fs::copy_file(CommittedBaseline(), tmp / "baseline.json");
  const std::string session_spec = "    session: {preset: s2-facade, seed: 1, frames: 2}\n";
  // Where the suite's s2-facade session is (rendered into the cache on first use).
  test::WriteFile(tmp / "find.yaml", "cases:\n  - name: find\n" + session_spec +
                                         "    calibration: truth\n    eval_frames: 1\n");
  const RegressRun find =
      Regress("--suite " + (tmp / "find.yaml") + " --baseline " + (tmp / "find.json"), tmp, "find");
  INFO(find.log);
  REQUIRE(find.exit_code == 0);
  const std::string session = CaseOf(find.json, "find")["inputs"]["session"];
  // truth/ with right_from_left turned by 0.05 deg about the left camera's y axis (relative yaw).
  Calibration cal = ReadCalDir(session + "/truth");
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(0.05 * M_PI / 180.0, Eigen::Vector3d::UnitY()));
  cal.rig.right_from_left = cal.rig.right_from_left * Rigid3(yaw, Eigen::Vector3d::Zero());
  WriteCalDir(tmp / "yawed", cal, false);
  test::WriteFile(tmp / "suite.yaml", "cases:\n" + Tsukuba() + "  - name: s2-facade-truth\n" +
                                          session_spec + "    calibration: " + (tmp / "yawed") +
                                          "\n");
  const RegressRun r = Regress(
      "--suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "baseline.json"), tmp, "run");
  INFO(r.log);
  CHECK(r.exit_code == 3);
  REQUIRE(r.json.is_object());
  CHECK(CaseOf(r.json, "s2-facade-truth")["status"] == "worse");
  CHECK(CaseOf(r.json, "tsukuba")["status"] == "pass");
  bool depth = false;
  for (const auto& w : r.json["worse"]) {
    CHECK(w["case"] == "s2-facade-truth");
    depth = depth || w["metric"] == "target_depth_error_m";
  }
  // f * 0.05 deg = 1.1 px of disparity bias: Z^2 / (f B) * 1.1 px = 0.2 m at the target's 21 m.
  CHECK(depth);
  CHECK(r.log.find("s2-facade-truth") != std::string::npos);
}

TEST_CASE("regress: bad input exits 2 naming the case and the key", "[regress][regression]") {
  test::TempDir tmp("regress-bad");
  struct Bad {
    std::string what, suite, expect;
  };
  const std::string venus_left = Middlebury("venus/im2.png");
  std::string missing = Tsukuba();
  missing.replace(missing.find("im3.png"), 7, "nope.png");
  std::string scale0 = Tsukuba(), scale1 = Tsukuba(), size = Tsukuba();
  scale0.replace(scale0.find("gt_scale: 16"), 12, "gt_scale: 0");
  scale1.replace(scale1.find("gt_scale: 16"), 12, "gt_scale: 1");
  size.replace(size.find(Middlebury("tsukuba/im4.png")), Middlebury("tsukuba/im4.png").size(),
               venus_left);
  const std::vector<Bad> cases = {
      {"missing file", "cases:\n" + missing, "case 'tsukuba'.left:"},
      {"gt_scale 0", "cases:\n" + scale0, "case 'tsukuba'.gt_scale: must be > 0"},
      {"wrong gt_scale", "cases:\n" + scale1, "case 'tsukuba'.gt_scale:"},
      {"size mismatch", "cases:\n" + size, "case 'tsukuba'.right: size"},
      {"unknown key", "cases:\n" + Tsukuba("    colour: true\n"),
       "case 'tsukuba'.colour: unknown key"},
      {"unknown tolerance metric", "cases:\n" + Tsukuba("    tolerances: {bad7_pct: 1}\n"),
       "case 'tsukuba'.tolerances.bad7_pct"},
      {"mask of another size", "cases:\n" + Tsukuba("    mask: " + venus_left + "\n"),
       "case 'tsukuba'.mask: size"},
      {"bad session",
       "cases:\n  - name: s\n    session: {preset: s2-facade, frames: 0}\n    calibration: truth\n",
       "case 's'.session.frames"},
      {"no calibration", "cases:\n  - name: s\n    session: {preset: s2-facade, frames: 1}\n",
       "case 's'.calibration: required"},
  };
  for (const auto& b : cases) {
    INFO(b.what);
    test::WriteFile(tmp / "suite.yaml", b.suite);
    const auto res =
        test::RunCli("regress --suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "b.json"));
    INFO(res.output);
    CHECK(res.exit_code == 2);
    CHECK(res.output.find(b.expect) != std::string::npos);
    CHECK(!fs::exists(tmp / "b.json"));
  }
  CHECK(test::RunCli("regress --suite " + (tmp / "none.yaml")).exit_code == 2);
  CHECK(test::RunCli("regress --suite " + (tmp / "suite.yaml") + " --jobs 0").exit_code == 2);
}

TEST_CASE("regress: record mode, improvements, and --update refusing worse values without --force",
          "[regress][regression]") {
  test::TempDir tmp("regress-update");
  test::WriteFile(tmp / "suite.yaml", "cases:\n" + Tsukuba());
  const std::string args = "--suite " + (tmp / "suite.yaml") + " --baseline " + (tmp / "b.json");
  const RegressRun rec = Regress(args, tmp, "rec");
  INFO(rec.log);
  REQUIRE(rec.exit_code == 0);
  CHECK(CaseOf(rec.json, "tsukuba")["status"] == "recorded");
  CHECK(rec.log.find("record mode") != std::string::npos);
  REQUIRE(fs::exists(tmp / "b.json"));
  const double bad2 = CaseOf(rec.json, "tsukuba")["metrics"]["all"]["bad2_pct"];
  auto set_recorded = [&](double value) {
    nlohmann::json b = nlohmann::json::parse(ReadText(tmp / "b.json"));
    b["cases"]["tsukuba"]["all"]["bad2_pct"]["value"] = value;
    test::WriteFile(tmp / "b.json", b.dump(2));
  };
  auto recorded = [&] {
    return nlohmann::json::parse(
               ReadText(tmp / "b.json"))["cases"]["tsukuba"]["all"]["bad2_pct"]["value"]
        .get<double>();
  };
  // The baseline was 5 points worse: an improvement, reported, suggests --update, exit 0.
  set_recorded(bad2 + 5);
  const RegressRun better = Regress(args, tmp, "better");
  INFO(better.log);
  CHECK(better.exit_code == 0);
  CHECK(CaseOf(better.json, "tsukuba")["status"] == "better");
  CHECK(better.log.find("--update") != std::string::npos);
  // The baseline was 5 points better: worse, exit 3; the failure table shows old, new, tolerance.
  set_recorded(bad2 - 5);
  const RegressRun worse = Regress(args, tmp, "worse");
  INFO(worse.log);
  CHECK(worse.exit_code == 3);
  REQUIRE(worse.json["worse"].size() == 1);
  CHECK(worse.json["worse"][0]["metric"] == "bad2_pct");
  CHECK(worse.json["worse"][0]["old"].get<double>() == Approx(bad2 - 5));
  CHECK(worse.json["worse"][0]["tolerance"].get<double>() == 1.0);
  // --update refuses to record the worse value; --update --force records it.
  CHECK(Regress(args + " --update", tmp, "update").exit_code == 3);
  CHECK(recorded() == Approx(bad2 - 5));
  CHECK(Regress(args + " --update --force", tmp, "force").exit_code == 0);
  CHECK(recorded() == bad2);
  CHECK(Regress(args, tmp, "again").exit_code == 0);
}

TEST_CASE("eval --thresholds: exit 3 naming the calibration and the figure", "[eval][regression]") {
  test::TempDir tmp("eval-thresholds");
  test::WriteSyntheticSession(tmp / "session");
  const std::string base =
      "eval --session " + (tmp / "session") + " --num-disparities 64 --thresholds ";
  test::WriteFile(tmp / "strict.yaml", "rect_median_abs_dy_px: 1.0e-9\n");
  auto res = test::RunCli(base + (tmp / "strict.yaml") + " --out " + (tmp / "e1"));
  INFO(res.output);
  CHECK(res.exit_code == 3);
  CHECK(res.output.find("truth: rectification median |dy|") != std::string::npos);
  CHECK(fs::exists(tmp / "e1/summary.json"));
  const auto valid = test::ValidateJson("summary", tmp / "e1/summary.json");
  INFO(valid.output);
  CHECK(valid.exit_code == 0);
  test::WriteFile(tmp / "lax.yaml", "rect_median_abs_dy_px: 0.5\n");
  res = test::RunCli(base + (tmp / "lax.yaml") + " --out " + (tmp / "e2"));
  INFO(res.output);
  CHECK(res.exit_code == 0);
  test::WriteFile(tmp / "typo.yaml", "rect_median_dy: 0.5\n");
  res = test::RunCli(base + (tmp / "typo.yaml") + " --out " + (tmp / "e3"));
  INFO(res.output);
  CHECK(res.exit_code == 2);
  // The reader names the file, the line and the key: "typo.yaml:1: rect_median_dy: unknown key".
  CHECK(res.output.find("typo.yaml:1: rect_median_dy: unknown key") != std::string::npos);
}
