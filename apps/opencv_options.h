// --image-size and --t-unit, shared by every command that reads a calibration of any format: what
// an OpenCV YAML file may not say for itself (core/calibration_io.h, OpenCvReadOptions).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "core/calibration_io.h"

namespace stereocal::apps {

inline void AddOpenCvReadOptions(CLI::App* cmd, OpenCvReadOptions* opencv) {
  cmd->add_option_function<std::string>(
      "--image-size",
      [opencv](const std::string& v) {
        int w = 0, h = 0;
        char x = 0, extra = 0;
        if (std::sscanf(v.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w <= 0 ||
            h <= 0)
          throw CLI::ValidationError("--image-size", "'" + v + "': expected WxH, e.g. 1224x1024");
        opencv->image_width = w;
        opencv->image_height = h;
      },
      "image size WxH of an OpenCV YAML input that has none (OpenCV's stereo_calib sample writes "
      "none); must match the file's when it has one");
  cmd->add_option("--t-unit", opencv->t_unit,
                  "unit of T in an OpenCV YAML input: m or mm (default: the file's T_unit, else "
                  "|T| < 2 is metres, |T| > 5 millimetres, in between must be given)")
      ->check(CLI::IsMember({"m", "mm"}));
}

}  // namespace stereocal::apps
