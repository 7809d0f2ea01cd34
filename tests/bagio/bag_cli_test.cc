// `stereocal import-bag` / `export-bag`: round trips through ROS1, ROS2 and MCAP bags, a bag from
// an independent writer (rosbags' Writer in bag_fixtures.py), selfcal on an imported session, the
// pairing tolerance in session.yaml, and every bad input (exit 2, nothing written to --out).
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/session.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::Run;
using stereocal::test::RunCli;
using stereocal::test::SourcePath;
using stereocal::test::TempDir;
namespace fs = std::filesystem;

namespace {

std::string Venv() {
  const char* env = std::getenv("STEREOCAL_VENV");
  return env ? env : SourcePath(".venv");
}

// bag_fixtures.py with the venv's python (rosbags, cv2, numpy).
test::CommandResult Fixtures(const std::string& args) {
  return Run(Venv() + "/bin/python " + SourcePath("tests/bagio/bag_fixtures.py") + " " + args);
}

std::string Contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A 4-pair simulated s2-facade session, made once per build of the CLI and shared by the tests
// of this file (read-only): made in a temporary folder, then renamed.
std::string SimSession() {
  struct stat st {};
  ::stat(STEREOCAL_CLI, &st);
  const fs::path dir = fs::current_path() / "tmp" / ("bagio-sim-" + std::to_string(st.st_mtime));
  const fs::path session = dir / "s2-facade-4";
  if (fs::exists(session / "session.yaml")) return session.string();
  fs::create_directories(dir);
  const fs::path tmp = dir / ("making-" + std::to_string(::getpid()));
  test::SimulateSession(tmp.string(), "s2-facade", 4);
  std::error_code ec;
  fs::rename(tmp, session, ec);  // another test process may have won the race: fine
  if (ec) fs::remove_all(tmp, ec);
  return session.string();
}

nlohmann::json InspectJson(const std::string& session, const std::string& extra = "") {
  const auto r = RunCli("inspect --json --session " + session + " " + extra);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.output.substr(r.output.find('{')));
}

std::string BagName(const std::string& format) {
  return format == "ros1" ? "bag.bag" : format == "mcap" ? "bag.mcap" : "bag";
}

// Nothing at `out`, and no temporary folder left beside it.
void CheckNothingWritten(const std::string& out) {
  CHECK_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path())) {
    const std::string name = e.path().filename().string();
    CHECK(name.find(".import-") == std::string::npos);
    CHECK(name.find(".export-") == std::string::npos);
  }
}

}  // namespace

TEST_CASE(
    "export-bag then import-bag gives the session back (ros1, ros2, mcap, raw and compressed)",
    "[integration][bagio]") {
  const std::string sim = SimSession();
  const nlohmann::json original = InspectJson(sim);
  TempDir tmp("bagio-rt");
  std::string imported_list;
  for (const std::string format : {"ros1", "ros2", "mcap"}) {
    for (const bool compressed : {false, true}) {
      const std::string variant = format + (compressed ? "-compressed" : "-raw");
      INFO(variant);
      fs::create_directories(tmp / variant);
      const std::string bag = tmp / (variant + "/" + BagName(format));
      const auto e = RunCli("export-bag --quiet --session " + sim + " --out " + bag + " --format " +
                            format + (compressed ? " --compressed" : ""));
      INFO(e.output);
      REQUIRE(e.exit_code == 0);
      REQUIRE(fs::exists(bag + ".mapping.yaml"));
      CHECK(fs::is_directory(bag) == (format == "ros2"));  // bare .mcap and .bag are files
      const std::string imported = tmp / (variant + "/imported");
      const auto i = RunCli("import-bag --quiet --bag " + bag + " --mapping " + bag +
                            ".mapping.yaml --out " + imported);
      INFO(i.output);
      REQUIRE(i.exit_code == 0);
      imported_list += " " + imported;
      const nlohmann::json back = InspectJson(imported);
      CHECK(back["pairs"] == original["pairs"]);
      CHECK(back["max_abs_pair_dt_ns"] == original["max_abs_pair_dt_ns"]);
      CHECK(back["pair_tolerance_ns"] == original["pair_tolerance_ns"]);
      CHECK(back["source_bag"]["name"] == BagName(format));
      CHECK(back["source_bag"]["topics"]["cam0"].get<std::string>().find("/stereocal/cam0/") == 0);
      CHECK(back["nav"]["samples"] == original["nav"]["samples"]);
      CHECK(back["targets"].size() == original["targets"].size());
      CHECK(back["baseline_m"] == original["baseline_m"]);
    }
  }
  // Identical pixels (PNG decoded), identical frame lists, nav/target values to 15 digits.
  const auto cmp = Fixtures("compare " + sim + imported_list);
  INFO(cmp.output);
  CHECK(cmp.exit_code == 0);
  // Exporting again without --force is refused and leaves the bag alone.
  const std::string bag = tmp / "ros1-raw/bag.bag";
  const auto size = fs::file_size(bag);
  const auto again = RunCli("export-bag --quiet --session " + sim + " --out " + bag);
  CHECK(again.exit_code == 2);
  CHECK_THAT(again.output, Catch::Contains("exists; use --force to overwrite it"));
  CHECK(fs::file_size(bag) == size);
}

TEST_CASE("a bag from an independent writer (ENU/FLU, bayer, 3 ms offset, dropped frame) imports",
          "[integration][bagio]") {
  TempDir tmp("bagio-ind");
  REQUIRE(Fixtures("independent " + tmp / "in").exit_code == 0);
  const auto r = RunCli("import-bag --quiet --bag " + tmp / "in/independent.bag" + " --mapping " +
                        tmp / "in/mapping.yaml" + " --out " + tmp / "s");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("1 left and 0 right frames unpaired"));
  const nlohmann::json expected = nlohmann::json::parse(Contents(tmp / "in/expected.json"));

  const Session s = Session::Open(tmp / "s");
  const auto pairs = s.Pairs();
  REQUIRE(pairs.size() == expected["pairs"].size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    CHECK(pairs[k].t_ns == expected["pairs"][k][0].get<int64_t>());
    CHECK(pairs[k].right_minus_left_ns == 3'000'000);
  }
  CHECK(s.PairToleranceText() == "5 ms (session.yaml pair_tolerance_ms)");
  // The dropped right frame's partner is listed in the report.
  const std::string report = Contents(tmp / "s/import_report.yaml");
  CHECK_THAT(report, Catch::Contains("[cam0, " +
                                     std::to_string(expected["unpaired_left"][0].get<int64_t>())));

  // bayer_rggb8 of a uniform (R, G, B) scene: grey 0.299 R + 0.587 G + 0.114 B. A wrong
  // pattern table would give R and B swapped (96.5).
  const cv::Mat left = cv::imread(pairs[0].left_path, cv::IMREAD_UNCHANGED);
  REQUIRE(left.type() == CV_8UC1);
  CHECK(std::abs(cv::mean(left(cv::Rect(4, 4, 56, 40)))[0] - expected["grey"].get<double>()) < 2.0);
  CHECK(left.cols == 64);
  CHECK(s.info().width == 64);

  // ENU/FLU quaternions -> NED/FRD roll, pitch, yaw; expected values from the writer's truth.
  const NavTrack nav = s.LoadNav();
  REQUIRE(nav.samples().size() == expected["nav"].size());
  for (size_t k = 0; k < nav.samples().size(); ++k) {
    const NavSample& n = nav.samples()[k];
    const auto& e = expected["nav"][k];
    CHECK(n.t_ns == e[0].get<int64_t>());
    CHECK(n.lat_deg == e[1].get<double>());
    CHECK(n.lon_deg == e[2].get<double>());
    CHECK(std::abs(n.roll - e[4].get<double>()) < 1e-12);
    CHECK(std::abs(n.pitch - e[5].get<double>()) < 1e-12);
    CHECK(std::abs(n.yaw - e[6].get<double>()) < 1e-12);
    CHECK(std::abs(n.std_north - 0.4) < 1e-12);  // ENU covariance order: north is [4]
    CHECK(std::abs(n.std_east - 0.3) < 1e-12);
  }
  const TargetTrack target = s.LoadTarget("target0");
  CHECK(target.samples().size() == expected["target0"].size());
  REQUIRE(s.TargetBoat("target0") != nullptr);
  CHECK(s.TargetBoat("target0")->size_m.x() == 5.0);

  // inspect prints the bag's provenance and pairs with session.yaml's 5 ms ...
  const auto text = RunCli("inspect --session " + tmp / "s");
  INFO(text.output);
  CHECK(text.exit_code == 0);
  CHECK_THAT(text.output,
             Catch::Contains("stereo pairs: 5 (tolerance 5 ms (session.yaml pair_tolerance_ms)"));
  CHECK_THAT(text.output, Catch::Contains("source bag: independent.bag"));
  CHECK_THAT(text.output, Catch::Contains("cam1=/right/image_raw"));
  CHECK_THAT(text.output, Catch::Contains("unpaired_cam0=1"));
  // ... and --pair-tolerance-ms overrides it: no 3 ms pair within 2 ms.
  const auto tight = RunCli("inspect --session " + tmp / "s" + " --pair-tolerance-ms 2");
  CHECK(tight.exit_code == 2);
  CHECK_THAT(tight.output, Catch::Contains("2 ms (--pair-tolerance-ms)"));
}

TEST_CASE("commands that read a session pair with session.yaml's pair_tolerance_ms",
          "[integration][bagio]") {
  // The simulated session with the right camera 3 ms late and pair_tolerance_ms: 1.
  const std::string sim = SimSession();
  TempDir tmp("bagio-tol");
  const std::string s = tmp / "s";
  fs::create_directories(s);
  std::string yaml = Contents(sim + "/session.yaml");
  yaml += "pair_tolerance_ms: 1\n";
  std::ofstream(s + "/session.yaml") << yaml;
  fs::create_directory_symlink(fs::absolute(sim + "/nav0"), s + "/nav0");
  for (const std::string cam : {"cam0", "cam1"}) {
    fs::create_directories(s + "/" + cam);
    std::ofstream out(s + "/" + cam + "/data.csv");
    out << "#timestamp [ns],filename\n";
    for (const ImageFrame& f :
         ReadFrameList(sim + "/" + cam + "/data.csv", sim + "/" + cam + "/data")) {
      out << f.t_ns + (cam == "cam1" ? 3'000'000 : 0) << "," << fs::absolute(f.path).string()
          << "\n";
    }
  }
  const std::string init = sim + "/truth";
  const auto sc = RunCli("selfcal --session " + s + " --init " + init + " --out " + tmp / "o");
  CHECK(sc.exit_code == 2);
  CHECK_THAT(sc.output, Catch::Contains("needs at least 2 stereo pairs, found 0 with pairing "
                                        "tolerance 1 ms (session.yaml pair_tolerance_ms)"));
  const auto ev = RunCli("eval --session " + s + " --cal truth=" + init + " --out " + tmp / "e");
  CHECK(ev.exit_code == 2);
  CHECK_THAT(ev.output, Catch::Contains("1 ms (session.yaml pair_tolerance_ms)"));
  const auto cal =
      RunCli("calibrate --quiet --board chessboard:9x6:0.1 --session " + s + " --out " + tmp / "c");
  CHECK(cal.exit_code == 2);
  CHECK_THAT(cal.output, Catch::Contains("1 ms (session.yaml pair_tolerance_ms)"));
  // The override reaches the reader: at 5 ms all 4 pairs are back.
  CHECK(InspectJson(s, "--pair-tolerance-ms 5")["pairs"] == 4);
  const auto bad = RunCli("inspect --session " + s + " --pair-tolerance-ms -1");
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.output, Catch::Contains("--pair-tolerance-ms"));
}

TEST_CASE("selfcal on an imported round-trip session equals selfcal on the original",
          "[integration][bagio]") {
  const std::string sim = SimSession();
  TempDir tmp("bagio-selfcal");
  REQUIRE(RunCli("export-bag --quiet --session " + sim + " --out " + tmp / "b.bag").exit_code == 0);
  REQUIRE(RunCli("import-bag --quiet --bag " + tmp / "b.bag" + " --mapping " +
                 tmp / "b.bag.mapping.yaml" + " --out " + tmp / "s")
              .exit_code == 0);
  for (const auto& [session, out] : {std::pair{sim, tmp / "a"}, std::pair{tmp / "s", tmp / "b"}}) {
    const auto r = RunCli("selfcal --threads 2 --frames 4 --session " + session + " --init " + sim +
                          "/truth --out " + out);
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  const Calibration a = ReadCalDir(tmp / "a"), b = ReadCalDir(tmp / "b");
  REQUIRE(a.rig.left.intrinsics.size() == b.rig.left.intrinsics.size());
  for (size_t k = 0; k < a.rig.left.intrinsics.size(); ++k) {
    CHECK(b.rig.left.intrinsics[k] == Approx(a.rig.left.intrinsics[k]).epsilon(1e-9).margin(1e-12));
    CHECK(b.rig.right.intrinsics[k] ==
          Approx(a.rig.right.intrinsics[k]).epsilon(1e-9).margin(1e-12));
  }
  double ra[6], rb[6];
  a.rig.right_from_left.ToRt(ra);
  b.rig.right_from_left.ToRt(rb);
  for (int k = 0; k < 6; ++k) CHECK(std::abs(ra[k] - rb[k]) < 1e-9);
}

TEST_CASE("import-bag bad input: exit 2 naming the file, key or topic, nothing written",
          "[integration][bagio]") {
  // Made once per process: the sections below rerun this test case from the top.
  static TempDir tmp("bagio-bad");
  static const bool made = Fixtures("bad " + tmp / "b").exit_code == 0;
  REQUIRE(made);
  struct Case {
    std::string name;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"missing_topic",
       {"in.bag", "'/right/image_rect'", "cam1", "topics present", "/right/image_raw"}},
      {"wrong_type", {"'/gps/fix'", "sensor_msgs/msg/NavSatFix", "expected sensor_msgs/msg/Image"}},
      {"empty", {"in.bag", "no messages"}},
      {"unindexed", {"in.bag", "not indexed", "rosbag reindex"}},
      {"size_differs", {"in.bag", "'/right/image_raw'", "32 x 24", "64 x 48"}},
      {"bad_step", {"in.bag", "'/right/image_raw'", "height x step", "1000000 x 64"}},
      {"typo", {"mapping.yaml:13", "key 'session.baseline'", "unknown key"}},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const std::string dir = tmp / ("b/" + c.name);
      const std::string out = dir + "/out";
      const auto r = RunCli("import-bag --quiet --bag " + dir + "/in.bag --mapping " + dir +
                            "/mapping.yaml --out " + out);
      INFO(r.output);
      CHECK(r.exit_code == 2);
      for (const std::string& p : c.parts) CHECK_THAT(r.output, Catch::Contains(p));
      CHECK_THAT(r.output, !Catch::Contains("Traceback"));
      CheckNothingWritten(out);
    }
  }
  SECTION("a non-empty --out needs --force") {
    const std::string dir = tmp / "b/missing_topic";
    fs::create_directories(tmp / "full");
    std::ofstream(tmp / "full/mine.txt") << "x";
    const auto r = RunCli("import-bag --bag " + tmp / "b/missing_topic/in.bag" + " --mapping " +
                          dir + "/mapping.yaml --out " + tmp / "full");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("not empty"));
    CHECK(fs::exists(tmp / "full/mine.txt"));
  }
  SECTION("a missing bag and a missing mapping file") {
    const auto r = RunCli("import-bag --bag " + tmp / "nope.bag" + " --mapping " +
                          tmp / "b/missing_topic/mapping.yaml" + " --out " + tmp / "o");
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("nope.bag: bag does not exist"));
    const auto m = RunCli("import-bag --bag " + tmp / "b/typo/in.bag" + " --mapping " +
                          tmp / "none.yaml" + " --out " + tmp / "o");
    CHECK(m.exit_code == 2);
    CHECK_THAT(m.output, Catch::Contains("none.yaml: mapping file does not exist"));
    CheckNothingWritten(tmp / "o");
  }
  SECTION("a missing venv says to run tools/setup.sh") {
    const auto r = Run("STEREOCAL_VENV=" + tmp / "novenv" + " " + STEREOCAL_CLI +
                       " import-bag --bag x.bag --mapping m.yaml --out " + tmp / "o");
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.output, Catch::Contains("tools/setup.sh"));
    CHECK_THAT(r.output, Catch::Contains(tmp / "novenv/bin/python"));
  }
}

TEST_CASE("session.yaml keeps pair_tolerance_ms and source_bag, bad values name the key",
          "[integration][bagio]") {
  TempDir tmp("bagio-yaml");
  SessionInfo info;
  info.width = 64;
  info.height = 48;
  info.pair_tolerance_ms = 3.5;
  SourceBag bag;
  bag.name = "ferry.bag";
  bag.size_bytes = 4183265213LL;  // > 2^31: must not pass through an int
  bag.sha256_first_mib = "ab12";
  bag.converter = "stereocal import-bag (bagio 0.1.0)";
  bag.topics = {{"cam0", "/left"}, {"cam1", "/right"}};
  bag.pairing = {{"pairs", 10}, {"max_abs_dt_ms", 3.25}};
  info.source_bag = bag;
  const std::string yaml = tmp / "session.yaml";
  WriteSessionInfo(yaml, info, false);
  const SessionInfo back = ReadSessionInfo(yaml);
  REQUIRE(back.pair_tolerance_ms);
  CHECK(*back.pair_tolerance_ms == 3.5);
  REQUIRE(back.source_bag);
  CHECK(back.source_bag->size_bytes == 4183265213LL);
  CHECK(back.source_bag->topics == bag.topics);
  CHECK(back.source_bag->pairing == bag.pairing);
  CHECK(back.source_bag->converter == bag.converter);

  const std::string text = Contents(yaml);
  for (const auto& [from, to, key] :
       {std::tuple<std::string, std::string, std::string>{"pair_tolerance_ms: 3.5",
                                                          "pair_tolerance_ms: -1",
                                                          "key 'pair_tolerance_ms': must be >= 0"},
        {"  size_bytes: 4183265213", "  size_bytes: 1.5", "key 'source_bag.size_bytes'"},
        {"  converter:", "  convertr:", "key 'source_bag.convertr': unknown key"}}) {
    std::string bad = text;
    bad.replace(bad.find(from), from.size(), to);
    std::ofstream(yaml, std::ios::trunc) << bad;
    try {
      ReadSessionInfo(yaml);
      FAIL("no error for " << to);
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains(yaml) && Catch::Contains(key));
    }
  }
}
