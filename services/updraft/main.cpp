// updraft: the user's command. Every subcommand registers itself in its own file
// (command.h); `updraft --help` lists them.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <map>

#include "command.h"
#include "util/error.h"

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("updraft");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$ %v");

  CLI::App app{"updraft: thermal detection by a tanh neuron, after Stankunas & Suzdalev (2011)"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  std::map<std::string, updraft::cli::CommandRun> runs;
  for (const auto& command : updraft::cli::commands()) {
    runs[command.name] = command.add(app);
    (void)app.get_subcommand(command.name);  // throws if a command registered under another name than it added
  }
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    return runs.at(app.get_subcommands().front()->get_name())();
  } catch (const updraft::InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
