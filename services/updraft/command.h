#pragma once
/// `updraft`'s subcommands register themselves. A command's file adds its subcommand and
/// options to the app and returns what runs it once the command line is parsed; one line at
/// the file's end registers it:
///
///     const bool kEchoRegistered = register_command({60, "echo", add_echo});
///
/// (named after the command: the unity build compiles several command files as one)
///
/// main.cpp knows no command by name: it adds them all (in their order, which is that of
/// `updraft --help`), parses, and runs the one given.

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace updraft::cli {

/// Runs a parsed command; returns the process's exit code.
using CommandRun = std::function<int()>;

struct Command {
  int order = 0;     ///< its place in `updraft --help`
  std::string name;  ///< as typed; unique
  /// Adds the subcommand and its options to `app`. The options live in what it returns.
  std::function<CommandRun(CLI::App& app)> add;
};

/// Keeps `command` for main. Returns true, so that a file can register at static
/// initialisation. Two commands of one name are a programming error (std::logic_error).
bool register_command(Command command);

/// Every registered command, by order.
std::vector<Command> commands();

/// The experiment `sweep` and `run` take when none is given (relative to the working folder).
inline constexpr const char* kDefaultExperiment = "deploy/experiments/paper.textproto";
/// Where a sweep of the experiment `name` writes when not told: out/<name>.
inline std::string default_out_dir(const std::string& name) { return "out/" + name; }

/// --domain and --qos, as every command that joins a DDS domain takes them.
void add_dds_options(CLI::App& command, std::optional<int>& domain, std::string& qos);

}  // namespace updraft::cli
