// `updraft report DIR`: redraws the plots of an output folder.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <memory>

#include "command.h"
#include "experiment/output.h"

namespace updraft::cli {
namespace {

CommandRun add_report(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* c = app.add_subcommand("report", "redraw the plots of an output folder");
  c->add_option("folder", *dir, "output folder of a sweep")->required()->check(CLI::ExistingDirectory);
  return [dir] {
    experiment::draw_plots(*dir, {});
    spdlog::info("plots redrawn in {}", *dir);
    return 0;
  };
}

[[maybe_unused]] const bool kReportRegistered = register_command({170, "report", add_report});

}  // namespace
}  // namespace updraft::cli
