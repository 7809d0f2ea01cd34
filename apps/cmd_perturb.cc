// stereocal perturb --session S --out S2 --cal CALDIR --right-rotation-deg R,P,Y
//                   --right-focal-scale F [--threads N] [--force]. Logic in sim/perturb.cc.
#include <iostream>
#include <vector>

#include "apps/commands.h"
#include "core/error.h"
#include "sim/perturb.h"

namespace stereocal::apps {

namespace {
struct PerturbArgs {
  sim::PerturbOptions options;
  std::vector<double> rotation_deg = {0, 0, 0};
};

void AddPerturbOptions(CLI::App* cmd, PerturbArgs* args) {
  sim::PerturbOptions& o = args->options;
  cmd->add_option("--session", o.session, "input session folder")->required();
  cmd->add_option("--out", o.out, "session folder to write")->required();
  cmd->add_option("--cal", o.cal, "the input session's CALDIR (pinhole, no distortion)")
      ->required();
  cmd->add_option(
         "--right-rotation-deg", args->rotation_deg,
         "R,P,Y: turn of the right camera about its centre, degrees, in calibration.json's "
         "relative_deg convention (left_from_right' = left_from_right Ry(Y) Rx(P) Rz(R); "
         "+Y turns it to the right, disparities grow)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--right-focal-scale", o.right_focal_scale,
                  "the right camera's fx and fy times this (default 1)");
  cmd->add_option("--threads", o.threads, "worker threads (default: all cores)");
  cmd->add_flag("--force", o.force, "write into an existing non-empty --out");
}

int RunPerturb(PerturbArgs& args) {
  const std::vector<double>& r = args.rotation_deg;
  if (r.size() != 3) throw InputError("perturb: --right-rotation-deg expects R,P,Y");
  args.options.right_rotation_deg = Eigen::Vector3d(r[0], r[1], r[2]);
  const sim::PerturbSummary s = sim::PerturbSession(args.options);
  std::cout << "perturb: wrote " << args.options.out << ": " << s.right_images
            << " right images warped; " << s.source << "\n";
  return 0;
}

}  // namespace

void AddPerturbCommand(CLI::App& root, Runner* run) {
  AddCommand<PerturbArgs>(
      root, run, "perturb",
      "write a session whose right camera is turned and its focal length scaled by a known "
      "amount (right images warped by the exact homography; truth/ = the changed calibration); "
      "rectified / distortion-free sessions only",
      AddPerturbOptions, RunPerturb);
}

}  // namespace stereocal::apps
