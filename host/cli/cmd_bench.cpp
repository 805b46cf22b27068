// `dpga bench`: runs the registered benchmark cases (see bench.h) and prints their figures.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli/bench.h"
#include "cli/command.h"
#include "util/error.h"

namespace dpga::cli {

std::vector<BenchCase*>& bench_registry() {
  static std::vector<BenchCase*> cases;
  return cases;
}

BenchCase::BenchCase(std::string n, std::string h, std::function<nlohmann::json(const BenchOptions&)> r)
    : name(std::move(n)), help(std::move(h)), run(std::move(r)) {
  bench_registry().push_back(this);
}

double peak_rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream s(line.substr(6));
      double kb = 0;
      s >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

namespace {
std::vector<std::string> selected;
BenchOptions options;
bool json_out = false;
bool list_only = false;

Command bench_command("bench", "speed / memory / footprint benchmarks (dpga bench --list)", [](CLI::App& app) {
  app.add_option("cases", selected, "cases to run (default: all)");
  app.add_flag("--quick", options.quick, "small problem sizes (smoke run)");
  app.add_option("--threads", options.threads, "threads (0 = the case's default)");
  app.add_flag("--list", list_only, "list the cases");
  add_json_flag(app, json_out);
  app.callback([] {
    if (list_only) {
      for (BenchCase* c : bench_registry()) std::printf("%-16s %s\n", c->name.c_str(), c->help.c_str());
      return;
    }
    std::vector<BenchCase*> run;
    for (const std::string& s : selected) {
      BenchCase* found = nullptr;
      for (BenchCase* c : bench_registry())
        if (c->name == s) found = c;
      require(found != nullptr, "unknown benchmark case '" + s + "' (dpga bench --list)");
      run.push_back(found);
    }
    if (selected.empty()) run = bench_registry();
    nlohmann::json all = nlohmann::json::object();
    for (BenchCase* c : run) {
      std::fprintf(stderr, "bench %s ...\n", c->name.c_str());
      nlohmann::json r = c->run(options);
      all[c->name] = r;
      if (!json_out) std::printf("%-16s %s\n", c->name.c_str(), r.dump().c_str());
    }
    if (json_out) std::printf("%s\n", all.dump(2).c_str());
  });
}, 800);
}  // namespace
}  // namespace dpga::cli
