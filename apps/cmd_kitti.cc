// stereocal import-kitti --drive DIR --out SESSION [--pair grey|colour] [--frames A:B]
// [--calib-out CALDIR] [--layout auto|sync|extract] [--oxts-timing nominal]
// [--lidar-timing image-index] [--lidar-index-offset N] [--oxts-offset-ms MS] [--force]. Logic in
// core/kitti_*.cc (docs/kitti.md).
#include <iostream>

#include "apps/commands.h"
#include "core/kitti.h"
#include "core/session.h"

namespace stereocal::apps {

namespace {

void AddImportKittiOptions(CLI::App* cmd, kitti::ImportOptions* opt) {
  cmd->add_option("--drive", opt->drive,
                  "the drive folder; calib_*.txt in it or in its parent (the DATE folder)")
      ->required();
  cmd->add_option("--out", opt->out, "session folder to write")->required();
  cmd->add_option("--pair", opt->pair, "grey (image_00/01) or colour (image_02/03)")
      ->check(CLI::IsMember({"grey", "colour"}))
      ->capture_default_str();
  cmd->add_option("--frames", opt->frames, "A:B: KITTI frame numbers A to B, both included");
  cmd->add_option("--calib-out", opt->calib_out,
                  "also write the pair's rectified calibration (P_rect) as a CALDIR");
  cmd->add_option("--layout", opt->layout,
                  "sync (rectified images) or extract (raw images, rectified at import); auto: "
                  "from the folder's name, else the first image's size")
      ->check(CLI::IsMember({"auto", "sync", "extract"}))
      ->capture_default_str();
  cmd->add_option("--oxts-timing", opt->oxts_timing,
                  "extract drive without oxts/timestamps.txt: nominal = packet i at the first "
                  "left image's time + i * 10 ms")
      ->check(CLI::IsMember({"nominal"}));
  cmd->add_option("--lidar-timing", opt->lidar_timing,
                  "extract drive without velodyne_points/timestamps.txt: image-index = scan i at "
                  "left image i's time")
      ->check(CLI::IsMember({"image-index"}));
  cmd->add_option("--oxts-offset-ms", opt->oxts_offset_ms,
                  "added to every OXTS time (a measured clock offset, docs/kitti.md)");
  cmd->add_option("--lidar-index-offset", opt->lidar_index_offset,
                  "with --lidar-timing image-index: scan i at left image i + N (a measured "
                  "offset, docs/kitti.md)");
  cmd->add_flag("--force", opt->force, "replace a non-empty --out / --calib-out");
}

int RunImportKitti(const kitti::ImportOptions& opt) {
  const kitti::ImportReport r = kitti::Import(opt);
  std::cout << r.ToText();
  const Session s = Session::Open(opt.out);
  std::cout << "import-kitti: " << opt.out << " opens: " << s.Pairs().size()
            << " stereo pairs at tolerance " << s.PairToleranceText() << "\n";
  if (!opt.calib_out.empty()) std::cout << "import-kitti: wrote " << opt.calib_out << "\n";
  return 0;
}

}  // namespace

void AddImportKittiCommand(CLI::App& root, Runner* run) {
  AddCommand<kitti::ImportOptions>(
      root, run, "import-kitti",
      "KITTI raw drive (DATE_drive_NNNN_sync or _extract folder) -> session folder with nav0 "
      "(OXTS) and "
      "lidar0 (Velodyne depth maps); optionally the drive's rectified calibration as a CALDIR",
      AddImportKittiOptions, RunImportKitti);
}

}  // namespace stereocal::apps
