// Tiny session folders for the zhang tests: session.yaml (core's writer) and camN/data.csv
// listing existing images by absolute path.
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "core/session.h"

namespace stereocal::test {

inline void MakeSession(const std::string& dir, const std::vector<std::vector<std::string>>& images,
                        int width, int height, const std::optional<BoardTarget>& target,
                        std::optional<double> baseline_m = std::nullopt) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  SessionInfo info;
  info.source = "zhang test";
  info.width = width;
  info.height = height;
  info.cameras.clear();
  for (size_t c = 0; c < images.size(); ++c) info.cameras.push_back("cam" + std::to_string(c));
  info.target = target;
  info.baseline_m = baseline_m;
  WriteSessionInfo(dir + "/session.yaml", info, true);
  for (size_t c = 0; c < images.size(); ++c) {
    const std::string cam = dir + "/cam" + std::to_string(c);
    fs::create_directories(cam + "/data");
    std::ofstream csv(cam + "/data.csv");
    csv << "#timestamp [ns],filename\n";
    for (size_t i = 0; i < images[c].size(); ++i)
      csv << (i + 1) * 100000000LL << "," << fs::absolute(images[c][i]).string() << "\n";
  }
}

inline BoardTarget Chessboard(int cols, int rows, double square_m) {
  BoardTarget t;
  t.type = "chessboard";
  t.cols = cols;
  t.rows = rows;
  t.square_m = square_m;
  return t;
}

// The left or right images of tests/data/opencv_stereo_chess (01..14 without 10).
inline std::vector<std::string> OpenCvStereoImages(const std::string& side) {
  std::vector<std::string> out;
  for (int i = 1; i <= 14; ++i) {
    if (i == 10) continue;
    char name[32];
    std::snprintf(name, sizeof(name), "%s%02d.jpg", side.c_str(), i);
    out.push_back(std::string(STEREOCAL_SOURCE_DIR) + "/tests/data/opencv_stereo_chess/" + name);
  }
  return out;
}

inline std::vector<std::string> SonyImages() {
  std::vector<std::string> out;
  for (int i = 1; i <= 13; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame%02d.jpg", i);
    out.push_back(std::string(STEREOCAL_SOURCE_DIR) + "/tests/data/boofcv_sony_chess/" + name);
  }
  return out;
}

}  // namespace stereocal::test
