// dpga: one command-line tool, one subcommand per pipeline stage (see DESIGN.md §2).
#include <algorithm>
#include <cstdio>
#include <exception>

#include "cli/command.h"
#include "util/error.h"

namespace dpga::cli {

std::vector<Command*>& registry() {
  static std::vector<Command*> commands;
  return commands;
}

Command::Command(std::string n, std::string h, std::function<void(CLI::App&)> a, int o)
    : name(std::move(n)), help(std::move(h)), add(std::move(a)), order(o) {
  registry().push_back(this);
}

void add_json_flag(CLI::App& app, bool& flag) {
  app.add_flag("--json", flag, "print a machine-readable JSON summary on stdout");
}

}  // namespace dpga::cli

int main(int argc, char** argv) {
  using namespace dpga::cli;
  CLI::App app{"dpga: GuidedAttention diffusion policy, from ODE simulation to a fixed-point controller"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dpga 0.1.0");
  // One line per failure: "dpga: error: <what>".
  auto one_line = [](const CLI::App*, const CLI::Error& e) {
    return std::string("dpga: error: ") + e.what() + "\n";
  };
  app.failure_message(one_line);
  auto cmds = registry();
  std::stable_sort(cmds.begin(), cmds.end(), [](Command* a, Command* b) { return a->order < b->order; });
  const char* running = "dpga";
  for (Command* c : cmds) {
    CLI::App* sub = app.add_subcommand(c->name, c->help);
    sub->failure_message(one_line);
    c->add(*sub);
  }
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      return app.exit(e);
    }
  } catch (const dpga::Error& e) {
    for (CLI::App* sub : app.get_subcommands()) running = sub->get_name().c_str();
    std::fprintf(stderr, "dpga %s: error: %s\n", running, e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dpga: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
