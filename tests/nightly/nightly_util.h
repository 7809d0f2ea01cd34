// Helpers of the nightly tests: short simulated sessions and a reference CALDIR.
#pragma once

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace stereocal::test {

constexpr int kNightlyFrames = 6;  // stereo pairs per simulated session (selfcal needs >= 2)

inline std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

inline nlohmann::json ReadJson(const std::string& path) {
  INFO(path);
  std::ifstream f(path);
  REQUIRE(f.is_open());
  return nlohmann::json::parse(f);
}

// Runs the CLI commands at the same time (the simulations are partly serial, so two of them fill
// the cores better than one after the other) and requires each to succeed.
inline void RunCliConcurrently(const std::vector<std::string>& commands) {
  std::vector<std::future<CommandResult>> runs;
  for (const auto& c : commands)
    runs.push_back(std::async(std::launch::async, [c] { return RunCli(c); }));
  for (auto& run : runs) {
    const CommandResult r = run.get();
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
}

// The base rig at half resolution next to `dir` (`dir`.rig.yaml): the same lenses, baseline and
// mounting with a quarter of the pixels (the focal lengths and principal point halved; the
// distortion acts on normalized coordinates and stays). The nightly tests check the workflow,
// not calibration accuracy, and rendering, features and SGBM scale with the pixel count.
inline std::string HalfResolutionRig(const std::string& dir) {
  std::string text = ReadText(SourcePath("scenarios/rig.yaml"));
  const std::string before = text;
  text = std::regex_replace(text, std::regex("width: 1224"), "width: 612");
  text = std::regex_replace(text, std::regex("height: 1024"), "height: 512");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"1238.0, 1238.0, 615.0, 538.0,", "619.0, 619.0, 307.5, 269.0,"},
           {"1236.5, 1236.5, 622.0, 533.0,", "618.25, 618.25, 311.0, 266.5,"}}) {
    const size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  }
  REQUIRE(text.find("width: 612") != std::string::npos);
  REQUIRE(text.find("height: 512") != std::string::npos);
  const std::string path = dir + ".rig.yaml";
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
  return path;
}

// A preset's scenario on the half-resolution rig, written next to `dir` (`dir`.yaml); with
// right_yaw_deg != 0 its right camera is turned that much further inwards than the base rig
// (instead of the preset's perturbation).
inline std::string HalfResolutionScenario(const std::string& dir, const std::string& preset,
                                          double right_yaw_deg = 0) {
  std::string text = ReadText(SourcePath("scenarios/" + preset + ".yaml"));
  REQUIRE(text.find("rig: rig.yaml") != std::string::npos);
  text = std::regex_replace(text, std::regex("rig: rig.yaml"), "rig: " + HalfResolutionRig(dir));
  if (right_yaw_deg != 0) {
    text = std::regex_replace(text, std::regex("rig_perturbation: \\{[^}]*\\}"),
                              "rig_perturbation: {right_yaw_deg: " + std::to_string(right_yaw_deg) +
                                  ", right_focal_scale: 1.003}");
    REQUIRE(text.find("right_yaw_deg: " + std::to_string(right_yaw_deg)) != std::string::npos);
  }
  std::ofstream(dir + ".yaml") << text;
  return dir + ".yaml";
}

// The simulation of the base rig as the onshore reference: a one-frame onshore session (the
// onshore preset renders the base rig unperturbed, docs/scenario-format.md) next to `dir`;
// CopyReference makes its truth the reference CALDIR `dir`.
inline std::string ReferenceSimulation(const std::string& dir) {
  return "simulate --scenario " + HalfResolutionScenario(dir + ".onshore", "onshore") +
         " --frames 1 --threads 2 --quiet --out " + dir + ".onshore";
}

inline void CopyReference(const std::string& dir) {
  std::filesystem::create_directories(dir);
  for (const char* f : {"left.cameramodel", "right.cameramodel"})
    std::filesystem::copy_file(dir + ".onshore/truth/" + f, dir + "/" + f);
}

// The simulation of a short s2-facade session; with right_yaw_deg != 0 its right camera is
// turned that much further inwards than the base rig (instead of the preset's 0.05 deg).
inline std::string SeaSimulation(const std::string& dir, double right_yaw_deg = 0) {
  return "simulate --scenario " + HalfResolutionScenario(dir, "s2-facade", right_yaw_deg) +
         " --frames " + std::to_string(kNightlyFrames) + " --threads 2 --quiet --out " + dir;
}

// The lines of a history.jsonl.
inline std::vector<nlohmann::json> History(const std::string& path) {
  std::vector<nlohmann::json> rows;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) rows.push_back(nlohmann::json::parse(line));
  return rows;
}

// The reference CALDIR and a night's folder of three sessions: `s2-a` (a short s2-facade
// session), `no_nav_name` (the same images without nav0/, so the epipolar method, and without
// truth/, which nothing checks there and eval would spend time on) and `broken` (no
// session.yaml, fails in selfcal).
inline void MakeReferenceAndDay(const std::string& reference, const std::string& day,
                                const std::string& no_nav_name) {
  RunCliConcurrently({ReferenceSimulation(reference), SeaSimulation(day + "/s2-a")});
  CopyReference(reference);
  const std::filesystem::path no_nav = std::filesystem::path(day) / no_nav_name;
  std::filesystem::create_directories(no_nav);
  for (const auto& e : std::filesystem::directory_iterator(day + "/s2-a"))
    if (e.path().filename() != "nav0" && e.path().filename() != "truth")
      std::filesystem::copy(e.path(), no_nav / e.path().filename(),
                            std::filesystem::copy_options::recursive |
                                std::filesystem::copy_options::create_hard_links);
  REQUIRE(std::filesystem::exists(no_nav / "session.yaml"));
  REQUIRE(!std::filesystem::exists(no_nav / "nav0"));
  std::filesystem::create_directories(day + "/broken/cam0");
  std::ofstream(day + "/broken/notes.txt") << "not a session\n";
}

// The count of a rule in Snakemake's job table ("selfcal        2"); -1 when absent.
inline int JobCount(const std::string& output, const std::string& rule) {
  std::smatch m;
  if (std::regex_search(output, m, std::regex("(^|\\n)" + rule + " +([0-9]+)\\s*(\\n|$)")))
    return std::stoi(m[2]);
  return -1;
}

}  // namespace stereocal::test
