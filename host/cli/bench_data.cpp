// Bench cases of host/data: HDF5 image compression (deflate level vs write/read speed and size)
// and LK keypoint tracking speed. Frames come from a recorded dataset when DPGA_BENCH_DATASET
// names one (representative renders), otherwise from a synthetic textured sequence.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>

#include "cli/bench.h"
#include "data/dataset.h"
#include "data/tracker.h"
#include "util/error.h"

namespace dpga::cli {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// Process CPU seconds: on a shared machine the wall clock also counts other people's work.
double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// A smooth textured background with a moving textured disc, 128x96 (like the tests' sequences).
data::Episode synthetic_episode(int steps) {
  data::Episode ep;
  ep.task = "bench";
  ep.condition = "id";
  ep.keypoints = {{"blob", true}, {"corner", false}};
  sim::Camera cam;
  cam.width = 128;
  cam.height = 96;
  cam.fx = cam.fy = 100;
  cam.cx = 63.5;
  cam.cy = 47.5;
  ep.cameras = {cam};
  ep.time.resize(steps);
  ep.joint_pos = data::RowMatrixXd::Zero(steps, data::kStateDim);
  ep.joint_vel = ep.joint_pos;
  ep.actions = ep.joint_pos;
  ep.keypoints_world.resize(steps, 6);
  ep.rgb.assign(1, std::vector<uint8_t>(static_cast<size_t>(steps) * 128 * 96 * 3));
  for (int t = 0; t < steps; ++t) {
    ep.time[t] = 0.1 * t;
    const double bx = 30 + 0.8 * t, by = 40 + 0.3 * t;
    ep.keypoints_world.row(t) << (bx - cam.cx) / cam.fx, (by - cam.cy) / cam.fy, 1, (100 - cam.cx) / cam.fx,
        (20 - cam.cy) / cam.fy, 1;
    uint8_t* img = ep.rgb[0].data() + static_cast<size_t>(t) * 128 * 96 * 3;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 128; ++x) {
        double r = std::hypot(x - bx, y - by);
        double g = r < 10 ? 150 + 50 * std::sin(0.9 * (x - bx) + 0.4 * (y - by)) + 40 * std::sin(-0.5 * (x - bx) + 1.1 * (y - by))
                          : 110 + 35 * std::sin(0.31 * x + 0.17 * y) + 20 * std::sin(-0.23 * x + 0.41 * y);
        for (int c = 0; c < 3; ++c)
          img[(y * 128 + x) * 3 + c] = static_cast<uint8_t>(std::clamp(g * (1.0 - 0.2 * c) + 10 * c, 0.0, 255.0));
      }
  }
  data::fill_projected_truth(ep);
  return ep;
}

std::vector<data::Episode> bench_episodes(const BenchOptions& o, std::string& source) {
  const char* path = std::getenv("DPGA_BENCH_DATASET");
  std::vector<data::Episode> eps;
  if (path && *path) {
    data::DatasetInfo info = data::read_dataset_info(path);
    const int n = std::min(info.num_episodes, o.quick ? 1 : 4);
    for (int i = 0; i < n; ++i) eps.push_back(data::read_episode(path, i));
    require(!eps.empty() && !eps[0].cameras.empty(), std::string("DPGA_BENCH_DATASET '") + path + "' has no frames");
    source = path;
  } else {
    for (int i = 0; i < (o.quick ? 1 : 4); ++i) eps.push_back(synthetic_episode(o.quick ? 30 : 150));
    source = "synthetic";
  }
  return eps;
}

nlohmann::json run_dataset_io(const BenchOptions& o) {
  std::string source;
  std::vector<data::Episode> eps = bench_episodes(o, source);
  double image_mib = 0;
  for (const data::Episode& ep : eps)
    for (const auto& f : ep.rgb) image_mib += f.size() / 1048576.0;
  const fs::path dir = fs::temp_directory_path() / ("dpga_bench_data_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  nlohmann::json out = {{"frames_from", source}, {"episodes", eps.size()}, {"image_mib", image_mib}};
  nlohmann::json levels = nlohmann::json::array();
  for (int level : {0, 1, 2, 4, 6}) {
    const std::string path = (dir / ("d" + std::to_string(level) + ".hdf5")).string();
    auto t0 = Clock::now();
    double c0 = cpu_seconds();
    data::write_dataset(path, eps, data::DatasetWriteOptions{level});
    const double tw = seconds_since(t0), cw = cpu_seconds() - c0;
    t0 = Clock::now();
    c0 = cpu_seconds();
    std::vector<data::Episode> back = data::read_dataset(path);
    const double tr = seconds_since(t0), cr = cpu_seconds() - c0;
    const double mib = fs::file_size(path) / 1048576.0;
    levels.push_back({{"deflate", level},
                      {"file_mib", mib},
                      {"ratio", image_mib / mib},
                      {"write_image_mib_per_s", image_mib / tw},
                      {"read_image_mib_per_s", image_mib / tr},
                      {"write_image_mib_per_cpu_s", image_mib / cw},
                      {"read_image_mib_per_cpu_s", image_mib / cr}});
  }
  fs::remove_all(dir);
  out["levels"] = levels;
  out["peak_rss_mib"] = peak_rss_mib();
  return out;
}

nlohmann::json run_lk_track(const BenchOptions& o) {
  std::string source;
  std::vector<data::Episode> eps = bench_episodes(o, source);
  int64_t frames = 0, lost = 0;
  auto t0 = Clock::now();
  const double c0 = cpu_seconds();
  for (data::Episode& ep : eps)
    for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c) {
      data::FirstFrameClicks clicks(ep.keypoints.size());
      const data::RowMatrixXd& tr = ep.camera_keypoints[c].truth;
      for (int k = 0; k < ep.num_keypoints(); ++k)
        if (std::isfinite(tr(0, 2 * k)) && ep.cameras[c].inside({tr(0, 2 * k), tr(0, 2 * k + 1)}))
          clicks[k] = Eigen::Vector2d(tr(0, 2 * k), tr(0, 2 * k + 1));
      data::annotate_camera(ep, c, clicks, data::TrackerParams{});
      frames += ep.num_steps();
      for (uint8_t s : ep.camera_keypoints[c].status) lost += s == uint8_t(data::KeypointStatus::kLost);
    }
  const double s = seconds_since(t0), cs = cpu_seconds() - c0;
  return {{"frames_from", source}, {"frames", frames}, {"frames_per_s", frames / s}, {"frames_per_cpu_s", frames / cs},
          {"lost_keypoint_frames", lost},
          {"width", eps[0].cameras[0].width}, {"height", eps[0].cameras[0].height}};
}

BenchCase dataset_io_case("dataset_io", "HDF5 write/read speed and size per image deflate level", run_dataset_io);
BenchCase lk_track_case("lk_track", "OpenCV LK labelling tracker, frames per second (FB check on)", run_lk_track);

}  // namespace
}  // namespace dpga::cli
