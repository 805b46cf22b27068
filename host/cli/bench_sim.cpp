// Bench cases of host/sim:
//   record   the scripted expert with one 128x96 front camera, single thread: simulated seconds
//            per wall (and CPU) second, rendered frames per second, physics-only throughput.
#include <chrono>
#include <ctime>

#include "cli/bench.h"
#include "sim/env.h"
#include "sim/expert.h"

namespace dpga::cli {
namespace {

using Clock = std::chrono::steady_clock;
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

struct Timing {
  double wall = 0, cpu = 0, sim = 0;
  int frames = 0;
};

// Runs the expert for `episodes` episodes of `task`; with render, also times rendering alone.
Timing run_expert(const std::string& task, int episodes, bool render, Timing* render_only) {
  Timing t;
  sim::EnvOptions opt;
  opt.render = false;  // images are rendered explicitly below so that rendering can be timed
  for (int e = 0; e < episodes; ++e) {
    sim::Env env(task, sim::Condition::Id, e % 10, static_cast<uint64_t>(e), opt);
    const auto w0 = Clock::now();
    const double c0 = cpu_seconds();
    env.reset();
    sim::Expert expert(env, static_cast<uint64_t>(e));
    std::vector<uint8_t> rgb;
    while (!expert.finished() && !env.done()) {
      if (render) {
        const auto r0 = Clock::now();
        const double rc0 = cpu_seconds();
        env.render(0, rgb);
        render_only->wall += std::chrono::duration<double>(Clock::now() - r0).count();
        render_only->cpu += cpu_seconds() - rc0;
        render_only->frames++;
        t.frames++;
      }
      env.step(expert.act(env));
    }
    t.wall += std::chrono::duration<double>(Clock::now() - w0).count();
    t.cpu += cpu_seconds() - c0;
    t.sim += env.time();
  }
  return t;
}

BenchCase record_case("record", "expert + 128x96 front camera: sim s per wall s, rendered frames/s",
                      [](const BenchOptions& o) {
  const int episodes = o.quick ? 1 : 3;
  nlohmann::json j;
  double sim = 0, wall = 0, cpu = 0, phys_sim = 0, phys_wall = 0, phys_cpu = 0;
  Timing render_total;
  for (const std::string& task : sim::task_names()) {
    Timing r;
    const Timing full = run_expert(task, episodes, true, &r);
    const Timing phys = run_expert(task, episodes, false, nullptr);
    j[task] = {{"sim_s_per_wall_s", full.sim / full.wall}, {"sim_s_per_cpu_s", full.sim / full.cpu},
               {"physics_only_sim_s_per_cpu_s", phys.sim / phys.cpu}, {"render_fps_cpu", r.frames / r.cpu}};
    sim += full.sim;
    wall += full.wall;
    cpu += full.cpu;
    phys_sim += phys.sim;
    phys_wall += phys.wall;
    phys_cpu += phys.cpu;
    render_total.frames += r.frames;
    render_total.wall += r.wall;
    render_total.cpu += r.cpu;
  }
  j["camera"] = "front 128x96, 1 thread";
  j["episodes_per_task"] = episodes;
  j["sim_s_per_wall_s"] = sim / wall;
  j["sim_s_per_cpu_s"] = sim / cpu;
  j["physics_only_sim_s_per_wall_s"] = phys_sim / phys_wall;
  j["physics_only_sim_s_per_cpu_s"] = phys_sim / phys_cpu;
  j["render_fps_wall"] = render_total.frames / render_total.wall;
  j["render_fps_cpu"] = render_total.frames / render_total.cpu;
  j["peak_rss_mib"] = peak_rss_mib();
  return j;
});

}  // namespace
}  // namespace dpga::cli
