// Hand-made session records and history for make_index.py (no stereocal run needed).
#pragma once

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/nightly/nightly_util.h"
#include "tests/test_util.h"

namespace stereocal::test {

inline nlohmann::json Record(const std::string& night, const std::string& session, double yaw,
                             const std::string& error = "") {
  nlohmann::json r = {{"night", night},
                      {"session", session},
                      {"status", error.empty() ? "ok" : "failed"},
                      {"error", error},
                      {"failed_step", error.empty() ? nullptr : nlohmann::json("selfcal")},
                      {"exit_code", error.empty() ? 0 : 1},
                      {"accepted", nullptr},
                      {"report", nullptr},
                      {"metrics", nlohmann::json::object()}};
  if (error.empty())
    r["metrics"] = {{"yaw_change_deg", yaw},
                    {"focal_change_left_pct", 0.1},
                    {"focal_change_right_pct", 0.2},
                    {"rect_median_abs_dy_px.selfcal", 0.03},
                    {"depth_bias_m.selfcal.0-25m", -0.2}};
  return r;
}

inline void WriteHistory(const std::string& path, const std::vector<nlohmann::json>& rows) {
  std::ofstream f(path);
  for (const auto& r : rows) f << r.dump() << "\n";
}

// Runs make_index.py index for NIGHT over the records (written next to OUT/index.html).
inline CommandResult RunIndex(const std::string& out, const std::string& night,
                              const std::vector<nlohmann::json>& records,
                              const std::string& thresholds) {
  std::string files;
  for (size_t i = 0; i < records.size(); ++i) {
    const std::string p = out + "/rec" + std::to_string(i) + ".json";
    std::ofstream(p) << records[i].dump();
    files += " '" + p + "'";
  }
  return Run(std::string(STEREOCAL_PYTHON) + " " + SourcePath("report/make_index.py") +
             " index --night " + night + " --thresholds " + thresholds + " --history " + out +
             "/history.jsonl --night-out " + out + "/night.json --html " + out +
             "/index.html --records" + files);
}

}  // namespace stereocal::test
