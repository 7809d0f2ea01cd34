// stereocal convert --in PATH --out PATH [--to caldir|mrcal|opencv|ros] [--camera left|right]
// [--image-size WxH] [--t-unit m|mm] [--force]. Logic in core/calibration_io_convert.cc.
#include <iostream>

#include "apps/commands.h"
#include "apps/opencv_options.h"
#include "core/calibration_io.h"

namespace stereocal::apps {

namespace {

void AddConvertOptions(CLI::App* cmd, ConvertOptions* opt) {
  cmd->add_option(
         "--in", opt->in,
         "CALDIR, or a .cameramodel / OpenCV YAML / ROS camera_info / Kalibr camchain "
         "file, or a folder with ROS left.yaml + right.yaml (format detected from content)")
      ->required();
  cmd->add_option("--out", opt->out,
                  "output: a folder name (CALDIR with every format by default), NAME.cameramodel "
                  "(mrcal), NAME.yml/.yaml (OpenCV unless --to ros)")
      ->required();
  cmd->add_option("--to", opt->to,
                  "output format; default from the --out name. mrcal/ros with a folder name write "
                  "left+right files into it")
      ->check(CLI::IsMember({"caldir", "mrcal", "opencv", "ros"}));
  cmd->add_option("--camera", opt->camera,
                  "write only this camera (needed for a stereo input into one .cameramodel or one "
                  "camera_info file)")
      ->check(CLI::IsMember({"left", "right"}));
  AddOpenCvReadOptions(cmd, &opt->opencv);
  cmd->add_flag("--force", opt->force, "overwrite existing output");
}

int PrintConversion(const ConvertOptions& opt) {
  for (const std::string& path : ConvertCalibration(opt)) std::cout << "wrote " << path << "\n";
  return 0;
}

}  // namespace

void AddConvertCommand(CLI::App& root, Runner* run) {
  AddCommand<ConvertOptions>(
      root, run, "convert",
      "Convert a calibration between formats: a calibration folder (CALDIR), mrcal .cameramodel, "
      "OpenCV stereo YAML, ROS camera_info YAML; Kalibr camchain YAML as input only",
      AddConvertOptions, PrintConversion);
}

}  // namespace stereocal::apps
