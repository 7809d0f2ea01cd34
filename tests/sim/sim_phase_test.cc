// Unit tests of the simulator's phases on their own: the scenario reader's pieces, the static
// scene's parts, and the simulator's session info, sample times, target ranges and reported nav.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <string>

#include "core/error.h"
#include "core/yaml_reader.h"
#include "sim/scenario_internal.h"
#include "sim/scene_internal.h"
#include "sim/simulator_internal.h"
#include "tests/sim/sim_test_scenes.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::sim;
using stereocal::sim::test_scenes::EmptySea;
using stereocal::test::InputErrorMessage;

TEST_CASE("ReadTrajectory: waypoints in order, seaway amplitudes, errors name the waypoint") {
  const YamlNode ok = ParseYaml(
      "waypoints: [{t_s: 0, ned_m: [0, 0, 0]}, {t_s: 10, ned_m: [100, 0, 0], yaw_deg: 90}]\n"
      "roll_amp_deg: 3\nroll_period_s: 6\n",
      "own.yaml", YamlKeyStyle::kBare);
  const Trajectory t = internal::ReadTrajectory(ok);
  REQUIRE(t.waypoints.size() == 2);
  CHECK(t.waypoints[1].t_s == 10);
  CHECK(t.waypoints[1].ned_m.x() == 100);
  CHECK(!t.waypoints[0].yaw_deg);
  CHECK(*t.waypoints[1].yaw_deg == 90);
  CHECK(t.roll_amp_deg == 3);
  CHECK(t.roll_period_s == 6);
  CHECK(t.pitch_period_s == Trajectory().pitch_period_s);  // default kept
  CHECK(t.Position(5).x() == Approx(50));

  const std::string order = InputErrorMessage([] {
    internal::ReadTrajectory(ParseYaml(
        "waypoints: [{t_s: 5, ned_m: [0, 0, 0]}, {t_s: 5, ned_m: [1, 0, 0]}]\n", "o.yaml"));
  });
  CHECK_THAT(order, Catch::Contains("o.yaml:1") && Catch::Contains("waypoints[1].t_s") &&
                        Catch::Contains("strictly increasing"));
  CHECK_THAT(
      InputErrorMessage([] { internal::ReadTrajectory(ParseYaml("waypoints: []\n", "e.yaml")); }),
      Catch::Contains("waypoints") && Catch::Contains("at least one"));
  CHECK_THAT(
      InputErrorMessage([] { internal::ReadTrajectory(ParseYaml("roll_amp_deg: 1\n", "m.yaml")); }),
      Catch::Contains("m.yaml") && Catch::Contains("waypoints missing"));
  CHECK_THAT(
      InputErrorMessage([] {
        internal::ReadTrajectory(ParseYaml("waypoints: [{t_s: 0, ned_m: [0, 0]}]\n", "n.yaml"));
      }),
      Catch::Contains("waypoints[0].ned_m") && Catch::Contains("3 numbers"));
}

TEST_CASE("ReadTiming: start time in ns, defaults kept, ranges checked") {
  const TimingSpec t = internal::ReadTiming(
      ParseYaml("{start_unix_s: 1700000000, frames: 12, right_delay_ms: 0.5}", "t.yaml"),
      TimingSpec());
  CHECK(t.start_ns == 1'700'000'000'000'000'000LL);
  CHECK(t.frames == 12);
  CHECK(t.right_delay_ms == 0.5);
  CHECK(t.frame_rate_hz == TimingSpec().frame_rate_hz);
  CHECK_THAT(InputErrorMessage(
                 [] { internal::ReadTiming(ParseYaml("{frames: 0}", "t.yaml"), TimingSpec()); }),
             Catch::Contains("frames") && Catch::Contains("out of range"));
  CHECK_THAT(InputErrorMessage([] {
               internal::ReadTiming(ParseYaml("{frame_rate: 2}", "t.yaml"), TimingSpec());
             }),
             Catch::Contains("frame_rate") && Catch::Contains("unknown key"));
}

TEST_CASE("ReadRigReference: a file name is relative to the scenario file, or the rig is inline") {
  test::TempDir dir("sim-rig");
  std::ofstream(dir / "myrig.yaml")
      << "rig:\n  width: 320\n  height: 256\n  lens_model: LENSMODEL_OPENCV5\n"
         "  left: {intrinsics: [320, 320, 160, 128, 0, 0, 0, 0, 0]}\n"
         "  right: {intrinsics: [321, 321, 161, 127, 0, 0, 0, 0, 0]}\n  baseline_m: 0.5\n";
  const std::string scenario = dir / "s.yaml";
  const RigSpec from_file = internal::ReadRigReference(ParseYaml("myrig.yaml", scenario), scenario);
  CHECK(from_file.width == 320);
  CHECK(from_file.baseline_m == 0.5);
  CHECK_THAT(InputErrorMessage(
                 [&] { internal::ReadRigReference(ParseYaml("nope.yaml", scenario), scenario); }),
             Catch::Contains(dir / "nope.yaml"));
  const Scenario s = EmptySea();
  CHECK(s.rig.left[0] == 320);
  CHECK(s.rig.baseline_m == 1.0);
}

TEST_CASE("static scene parts: tag bitmaps of the used ids, tag boards facing the viewer, boxes") {
  Scenario s = EmptySea();
  TagBoardSpec tb;
  tb.center_ned_m = Eigen::Vector3d(40, 0, -4);
  tb.facing_deg = 180;  // printed side faces south, towards an observer at the origin
  tb.cols = 2;
  tb.rows = 1;
  tb.first_id = 5;
  s.tag_boards.push_back(tb);
  BoxSpec box;
  box.center_ned_m = Eigen::Vector3d(60, 0, -5);
  box.size_m = Eigen::Vector3d(10, 10, 10);
  box.texture = "foliage";
  s.boxes = {box, box};
  s.boxes[1].seed = 2;

  StaticScene scene;
  internal::LoadTagCells(s, &scene);
  REQUIRE(scene.tag_cells.size() == 587);
  std::set<int> filled;
  for (size_t id = 0; id < scene.tag_cells.size(); ++id)
    if (!scene.tag_cells[id].empty()) filled.insert(static_cast<int>(id));
  CHECK(filled == std::set<int>{5, 6});
  const int tw = scene.tag_total_width;
  REQUIRE(scene.tag_cells[5].size() == static_cast<size_t>(tw * tw));
  CHECK(scene.tag_cells[5][0] == 1);  // white outer border
  CHECK(scene.tag_cells[5][scene.tag_border_start * tw + scene.tag_border_start] == 0);  // black

  internal::AddTagBoards(s, &scene);
  REQUIRE(scene.rects.size() == 1);
  const Rect& r = scene.rects[0];
  CHECK(r.material.kind == Material::kTagGrid);
  CHECK(r.material.u0 == 5);
  CHECK(r.size_u == Approx(2 * (tb.tag_size_m + tb.gap_m) + tb.gap_m));
  CHECK((r.sphere_center - tb.center_ned_m).norm() < 1e-9);
  CHECK(r.normal.x() == Approx(-1).margin(1e-12));  // towards the observer (south)

  internal::AddBoxes(s, 2, &scene);
  CHECK(scene.rects.size() == 1 + 2 * 5);  // no bottom faces
  REQUIRE(scene.textures.size() == 2);
  CHECK(scene.rects[1].material.texture == scene.textures[0].get());
  CHECK(scene.rects[6].material.texture == scene.textures[1].get());
}

TEST_CASE("session info: onshore sessions carry the board, sea sessions the mount and the boats") {
  Scenario s = EmptySea();
  TargetSpec boat;
  boat.name = "target0";
  boat.trajectory.waypoints.push_back(Waypoint{0, Eigen::Vector3d(30, 0, 0), 0.0});
  s.targets.push_back(boat);
  const SessionInfo sea = internal::MakeSessionInfo(s, 9);
  CHECK(sea.width == 320);
  CHECK(sea.source.find("empty-sea, seed 9") != std::string::npos);
  REQUIRE(sea.body_from_cam0);
  REQUIRE(sea.target_boats.size() == 1);
  CHECK(sea.target_boats[0].size_m == boat.size_m);
  CHECK(!sea.target);

  s.kind = "onshore";
  s.onshore.board.cols = 10;
  s.onshore.board.rows = 7;
  const SessionInfo on = internal::MakeSessionInfo(s, 1);
  REQUIRE(on.target);
  CHECK(on.target->cols == 9);  // inner corners
  CHECK(on.target->rows == 6);
  CHECK(!on.body_from_cam0);
  CHECK(on.target_boats.empty());
}

TEST_CASE("sample times include the end; target ranges; reported nav without errors is the truth") {
  const std::vector<double> times = internal::SampleTimes(-1, 1, 10);
  REQUIRE(times.size() == 21);
  CHECK(times.front() == -1);
  CHECK(times.back() == Approx(1));

  Scenario s = EmptySea();
  TargetSpec boat;
  // 30 m ahead of the bow (body x = north), level with the cameras' centre.
  boat.trajectory.waypoints.push_back(Waypoint{0, Eigen::Vector3d(30, 0, -2), 0.0});
  s.targets.push_back(boat);
  const std::vector<double> ranges = internal::TargetRanges(s, s.TrueRig());
  REQUIRE(ranges.size() == 3);
  for (double r : ranges) CHECK(r == Approx(30).margin(1e-9));
  s.targets[0].trajectory.waypoints[0].ned_m = Eigen::Vector3d(-30, 0, -2);  // astern
  for (double r : internal::TargetRanges(s, s.TrueRig())) CHECK(r == -1);

  s.nav_position_error = ErrorModel();  // no errors at all
  s.nav_attitude_error = ErrorModel();
  s.timing.nav_clock_offset_ms = 2;
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const std::vector<NavSample> nav = internal::ReportedNav(s, 1, ned, {0.0, 0.5});
  REQUIRE(nav.size() == 2);
  CHECK(nav[1].t_ns == s.timing.start_ns + 500'000'000 + 2'000'000);
  CHECK(nav[0].lat_deg == Approx(s.origin_lat_deg).margin(1e-12));
  CHECK(nav[0].lon_deg == Approx(s.origin_lon_deg).margin(1e-12));
  CHECK(nav[0].std_north == 0);
  CHECK(nav[0].yaw == Approx(0).margin(1e-12));
}
