#pragma once
// Subcommand registry of the `dpga` CLI. Each cmd_<name>.cpp defines one static
// `dpga::cli::Command` whose `add` function declares its options on a CLI11 subcommand and sets
// its callback; main() builds the app from the registry, catches dpga::Error and prints one line.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace dpga::cli {

struct Command {
  std::string name;
  std::string help;
  std::function<void(CLI::App&)> add;  // declare options, then app.callback(...)
  int order = 100;                       // position in --help (pipeline order)
  Command(std::string name, std::string help, std::function<void(CLI::App&)> add, int order = 100);
};

std::vector<Command*>& registry();

// Whether --json was given to the running subcommand (each command adds it via add_json_flag).
void add_json_flag(CLI::App& app, bool& flag);

}  // namespace dpga::cli
