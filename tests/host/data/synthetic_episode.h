#pragma once
// Synthetic episodes with known keypoint truth for the data tests: a band-limited textured
// background with a textured disc ("blob") moving by sub-pixel steps, optionally leaving the
// image or sliding under an occluder. Pixels are sampled from continuous functions, so the
// blob centre is the exact truth of the dynamic keypoint at any sub-pixel position.
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>

#include "data/episode.h"

namespace dpga::data::synth {

struct SyntheticOptions {
  int width = 128, height = 96;
  int steps = 40;
  double radius = 10.0;  // blob radius [px]
  // Blob centre at step t [px].
  std::function<Eigen::Vector2d(int)> path = [](int t) { return Eigen::Vector2d(40.0 + 0.73 * t, 45.0 + 0.31 * t); };
  Eigen::Vector2d static_point = Eigen::Vector2d(100.25, 20.5);
  // Occluder: a flat grey rectangle [x0, x1] x [y0, y1] covering everything from step occlude_from on.
  int occlude_from = -1;
  double occ_x0 = 0, occ_x1 = 0, occ_y0 = 0, occ_y1 = 0;
  uint64_t seed = 7;
  double blob_rotation_per_step = 0.0;  // [rad] the blob's texture turns about its centre
};

inline double smoothstep(double e0, double e1, double x) {
  double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Camera with identity extrinsics: world (X, Y, 1) projects to (fx X + cx, fy Y + cy).
inline sim::Camera synthetic_camera(int w, int h) {
  sim::Camera c;
  c.name = "front";
  c.width = w;
  c.height = h;
  c.fx = c.fy = 100.0;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  return c;
}

inline Eigen::Vector3d unproject(const sim::Camera& c, const Eigen::Vector2d& uv) {
  return Eigen::Vector3d((uv.x() - c.cx) / c.fx, (uv.y() - c.cy) / c.fy, 1.0);
}

// Fills every field of an Episode (states/actions are smooth random curves).
inline Episode make_synthetic_episode(const SyntheticOptions& o = {}) {
  Episode ep;
  ep.task = "ring";
  ep.condition = "id";
  ep.world_idx = 3;
  ep.seed = 0xDEADBEEFCAFEull + o.seed;
  ep.episode_index = 5;
  ep.success = true;
  ep.keypoints = {{"ring_low", true}, {"pole_base", false}};
  sim::Camera cam = synthetic_camera(o.width, o.height);
  ep.cameras = {cam};
  const int T = o.steps, W = o.width, H = o.height;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 2 * M_PI);
  // Band-limited textures: sums of sinusoids with random phases (periods >= ~4 px).
  double bph[6], oph[6];
  for (int i = 0; i < 6; ++i) bph[i] = U(rng), oph[i] = U(rng);
  auto background = [&](double x, double y) {
    return 110 + 35 * std::sin(0.31 * x + 0.17 * y + bph[0]) + 25 * std::sin(-0.23 * x + 0.41 * y + bph[1]) +
           15 * std::sin(0.83 * x + 0.57 * y + bph[2]) + 12 * std::sin(1.1 * x - 0.7 * y + bph[3]);
  };
  auto blob = [&](double x, double y) {  // in blob coordinates
    return 150 + 50 * std::sin(0.9 * x + 0.4 * y + oph[0]) + 40 * std::sin(-0.5 * x + 1.1 * y + oph[1]);
  };
  ep.time.resize(T);
  ep.joint_pos.resize(T, kStateDim);
  ep.joint_vel.resize(T, kStateDim);
  ep.actions.resize(T, kActionDim);
  ep.keypoints_world.resize(T, 6);
  ep.rgb.assign(1, std::vector<uint8_t>(static_cast<size_t>(T) * W * H * 3));
  for (int t = 0; t < T; ++t) {
    ep.time[t] = 0.1 * t;
    for (int j = 0; j < kStateDim; ++j) {
      ep.joint_pos(t, j) = std::sin(0.1 * t + j) + 1e-3 * U(rng);
      ep.joint_vel(t, j) = std::cos(0.1 * t + j) - 1e-3 * U(rng);
      ep.actions(t, j) = std::sin(0.1 * (t + 1) + j) + 1e-9 * U(rng);
    }
    const Eigen::Vector2d c = o.path(t);
    ep.keypoints_world.row(t).segment<3>(0) = unproject(cam, c).transpose();
    ep.keypoints_world.row(t).segment<3>(3) = unproject(cam, o.static_point).transpose();
    uint8_t* img = ep.rgb[0].data() + static_cast<size_t>(t) * W * H * 3;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double dx = x - c.x(), dy = y - c.y();
        const double a = 1.0 - smoothstep(o.radius - 1.5, o.radius + 1.5, std::hypot(dx, dy));
        const double th = o.blob_rotation_per_step * t;
        const double rx = std::cos(th) * dx + std::sin(th) * dy, ry = -std::sin(th) * dx + std::cos(th) * dy;
        double g = a * blob(rx, ry) + (1 - a) * background(x, y);
        bool occluded = o.occlude_from >= 0 && t >= o.occlude_from && x >= o.occ_x0 && x <= o.occ_x1 &&
                        y >= o.occ_y0 && y <= o.occ_y1;
        if (occluded) g = 60;
        const double rgb[3] = {g, 0.8 * g + 20 * a, 0.6 * g + 40};
        for (int ch = 0; ch < 3; ++ch)
          img[(static_cast<size_t>(y) * W + x) * 3 + ch] = static_cast<uint8_t>(std::lround(std::clamp(rgb[ch], 0.0, 255.0)));
      }
  }
  fill_projected_truth(ep);
  return ep;
}

}  // namespace dpga::data::synth
