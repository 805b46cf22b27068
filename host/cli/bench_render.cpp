// `dpga bench render`: frames per second of the software renderer on a representative scene
// (sim::make_benchmark_scene: table with App-OOD patches, arm, gripper, ring, poles, two boxes,
// 40 particles; ~80 shapes), one core, at 128x96 and 320x224, for 1, 2 (default) and 3x3 samples
// per pixel. fps_* count frames per second of the rendering thread's CPU time (one core);
// wall_fps_* per wall-clock second (lower when other processes share the core).
#include <chrono>
#include <ctime>
#include <string>
#include <vector>

#include "cli/bench.h"
#include "sim/render.h"
#include "sim/texture.h"

namespace dpga::cli {
namespace {

struct Measured {
  double fps_cpu;   // frames per second of this thread's CPU time (robust on a loaded machine)
  double fps_wall;  // frames per wall-clock second
  long triangles;
};

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Measured frames_per_second(const std::vector<sim::Scene>& scenes, int w, int h, int supersample, double seconds) {
  sim::RenderOptions opt;
  opt.supersample = supersample;
  sim::Renderer r(sim::make_benchmark_camera(w, h), opt);
  std::vector<uint8_t> rgb;
  r.render(scenes[0], rgb);  // warm up: buffers, packed texture
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  const double cpu_start = thread_cpu_seconds();
  long frames = 0, triangles = 0;
  double cpu = 0;
  do {
    r.render(scenes[frames % scenes.size()], rgb);
    triangles += r.stats().triangles_rasterized;
    ++frames;
    cpu = thread_cpu_seconds() - cpu_start;
  } while (cpu < seconds || frames < 10);
  const double wall = std::chrono::duration<double>(clock::now() - start).count();
  return {frames / cpu, frames / wall, triangles / frames};
}

BenchCase render_case("render", "software renderer frames/s, ~80-shape scene, 128x96 and 320x224", [](const BenchOptions& o) {
  const sim::Texture table = sim::make_table_texture(true, 1, 480, 360);
  std::vector<sim::Scene> scenes;
  for (int i = 0; i < 16; ++i) scenes.push_back(sim::make_benchmark_scene(&table, 40, 0.4 * i));
  const double seconds = o.quick ? 0.2 : 1.5;
  nlohmann::json j;
  j["shapes"] = scenes[0].shapes.size();
  j["supersample_default"] = sim::RenderOptions{}.supersample;
  for (auto [w, h] : {std::pair{128, 96}, std::pair{320, 224}}) {
    const std::string res = std::to_string(w) + "x" + std::to_string(h);
    for (int ss : {1, 2, 3}) {
      const Measured m = frames_per_second(scenes, w, h, ss, seconds);
      const std::string key = res + (ss == sim::RenderOptions{}.supersample ? "" : "_ss" + std::to_string(ss));
      j["fps_" + key] = m.fps_cpu;
      j["wall_fps_" + key] = m.fps_wall;
      j["triangles_per_frame_" + key] = m.triangles;
    }
  }
  return j;
});

}  // namespace
}  // namespace dpga::cli
