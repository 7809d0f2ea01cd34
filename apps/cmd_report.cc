// stereocal report --eval DIR --out report.html [--force]
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "eval/report_demo.h"

namespace stereocal::apps {

void AddReportCommand(CLI::App& root, Runner* run) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = root.add_subcommand("report", "self-contained HTML report from an eval folder (report/make_report.py)");
  cmd->add_option("--eval", o->eval_dir, "folder written by stereocal eval")->required();
  cmd->add_option("--out", o->out, "report.html to write")->required();
  cmd->add_flag("--force", o->force, "overwrite an existing --out");
  cmd->callback([run, o] {
    *run = [o] {
      RunReport(*o);
      std::cout << "report: " << o->out << "\n";
      return 0;
    };
  });
}

}  // namespace stereocal::apps
