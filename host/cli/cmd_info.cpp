// `dpga info`: versions and build configuration, for bug reports.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/command.h"

namespace {
bool json_out = false;

dpga::cli::Command info_command("info", "print the build configuration", [](CLI::App& app) {
  dpga::cli::add_json_flag(app, json_out);
  app.callback([] {
    nlohmann::json j = {{"version", "0.1.0"}, {"compiler", __VERSION__}, {"cxx", __cplusplus}};
    if (json_out)
      std::printf("%s\n", j.dump(2).c_str());
    else
      std::printf("dpga 0.1.0 (%s)\n", __VERSION__);
  });
}, 900);
}  // namespace
