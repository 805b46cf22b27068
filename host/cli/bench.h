#pragma once
// Benchmark registry behind `dpga bench`. Each room adds its cases in host/cli/bench_<room>.cpp
// with a static dpga::cli::BenchCase; `dpga bench [case ...] [--quick] [--json]` runs them and
// prints the figures (speed and memory targets are checked here, never by timed tests).
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dpga::cli {

struct BenchOptions {
  bool quick = false;   // smaller problem sizes, for a smoke run
  int threads = 0;      // 0 = the case's default
};

struct BenchCase {
  std::string name;
  std::string help;
  // Returns the measured figures as JSON (numbers with units in the key names, e.g. "fps",
  // "sim_s_per_wall_s", "samples_per_s", "peak_rss_mib").
  std::function<nlohmann::json(const BenchOptions&)> run;
  BenchCase(std::string name, std::string help, std::function<nlohmann::json(const BenchOptions&)> run);
};

std::vector<BenchCase*>& bench_registry();

// Peak resident set size of this process so far [MiB] (from /proc/self/status VmHWM).
double peak_rss_mib();

}  // namespace dpga::cli
