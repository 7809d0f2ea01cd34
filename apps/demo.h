// `stereocal demo`: the whole chain on simulated data (simulate onshore and at sea, calibrate,
// selfcal with both methods, eval, report), each step this binary run as a child process.
#pragma once

#include <string>

namespace stereocal::apps {

struct DemoOptions {
  std::string out;
  bool force = false;
  int onshore_frames = 0;  // 0: preset default
  int sea_frames = 0;      // s2-facade pairs (the first N; 0: all 147 of the preset)
  int eval_frames = 6;     // frames evaluated (SGBM + ground truth per frame and calibration)
  std::string self_exe;    // the stereocal binary; default /proc/self/exe
  void Check() const;
};

// Returns 0 on success; the exit code of the first failing step otherwise.
int RunDemo(const DemoOptions& options);

}  // namespace stereocal::apps
