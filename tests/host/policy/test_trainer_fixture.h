#pragma once
// Tiny configs and synthetic annotated datasets for the trainer / float policy / CLI tests:
// 32x32 images of a red square moving across a gradient (keypoint 0, tracked) and a fixed blue
// dot (keypoint 1, static); the state follows the square, the action leads it by one step.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "data/dataset.h"
#include "policy/config.h"

namespace dpga::test {

inline nlohmann::json tiny_config_json() {
  std::ifstream f("models/configs/m7.json");
  nlohmann::json j = nlohmann::json::parse(f);
  j["name"] = "tiny";
  j["image_width"] = 32;
  j["image_height"] = 32;
  j["backbone"] = {{"stage_widths", {8, 8}}, {"blocks_per_stage", 1}};
  j["attention"]["d_model"] = 16;
  j["attention"]["heads"] = 2;
  j["attention"]["ffn_dim"] = 32;
  j["attention"]["encoder_layers"] = 1;
  j["attention"]["decoder_layers"] = 1;
  j["unet"] = {{"down_dims", {8, 16}}, {"kernel_size", 3}, {"groups", 4}, {"step_embed_dim", 16}};
  j["diffusion"]["ddim_steps"] = 4;
  j["train"]["batch_size"] = 4;
  j["train"]["lr"] = 1e-3;
  j["train"]["warmup_steps"] = 2;
  j["train"]["steps"] = 10;
  j["train"]["checkpoint_every"] = 4;
  return j;
}

inline policy::PolicyConfig tiny_config() { return policy::PolicyConfig::from_json(tiny_config_json()); }

inline data::Episode tiny_episode(int T, int seed, bool annotate) {
  const int W = 32, H = 32, K = 2;
  data::Episode ep;
  ep.task = "ring";
  ep.condition = "id";
  ep.seed = static_cast<uint64_t>(seed);
  ep.episode_index = seed;
  sim::Camera cam;
  cam.name = "front";
  cam.width = W;
  cam.height = H;
  cam.fx = cam.fy = 30;
  cam.cx = cam.cy = 15.5;
  ep.cameras = {cam};
  ep.keypoints = {{"ring_low", true}, {"pole_base", false}};
  ep.time.resize(T);
  ep.joint_pos.resize(T, 7);
  ep.joint_vel = data::RowMatrixXd::Zero(T, 7);
  ep.actions.resize(T, 7);
  ep.keypoints_world = data::RowMatrixXd::Zero(T, 3 * K);
  ep.rgb.assign(1, std::vector<uint8_t>(static_cast<size_t>(T) * W * H * 3));
  data::CameraKeypoints ck;
  ck.truth.resize(T, 2 * K);
  auto square = [&](int t) {
    const double a = 0.15 * t + 0.7 * seed;
    return std::pair<double, double>(16 + 9 * std::cos(a), 16 + 9 * std::sin(a));
  };
  for (int t = 0; t < T; ++t) {
    ep.time[t] = 0.1 * t;
    auto [cx, cy] = square(t);
    auto [nx, ny] = square(t + 1);
    for (int j = 0; j < 7; ++j) {
      ep.joint_pos(t, j) = (j % 2 ? cx : cy) / 32.0 + 0.1 * j;
      ep.actions(t, j) = (j % 2 ? nx : ny) / 32.0 + 0.1 * j;
    }
    uint8_t* img = ep.rgb[0].data() + static_cast<size_t>(t) * W * H * 3;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        uint8_t* p = img + (static_cast<size_t>(y) * W + x) * 3;
        p[0] = static_cast<uint8_t>(40 + 3 * x), p[1] = static_cast<uint8_t>(120 + 2 * y), p[2] = 60;
        if (std::fabs(x - cx) <= 3 && std::fabs(y - cy) <= 3) p[0] = 250, p[1] = 20, p[2] = 20;
        if (std::hypot(x - 24.0, y - 6.0) <= 2) p[0] = 20, p[1] = 20, p[2] = 250;
      }
    ck.truth(t, 0) = cx, ck.truth(t, 1) = cy, ck.truth(t, 2) = 24, ck.truth(t, 3) = 6;
  }
  if (annotate) {
    ck.annotated = ck.truth;
    ck.status.resize(static_cast<size_t>(T) * K);
    for (int t = 0; t < T; ++t) {
      ck.status[t * K] = uint8_t(t == 0 ? data::KeypointStatus::kClicked : data::KeypointStatus::kTracked);
      ck.status[t * K + 1] = uint8_t(t == 0 ? data::KeypointStatus::kClicked : data::KeypointStatus::kStatic);
    }
  }
  ep.camera_keypoints = {ck};
  return ep;
}

inline void write_tiny_dataset(const std::string& path, int episodes, bool annotate, int T = 24) {
  data::DatasetWriter w(path);
  for (int e = 0; e < episodes; ++e) w.append(tiny_episode(T + (e % 3), e, annotate));
  w.commit();
}

inline std::string temp_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path p = fs::temp_directory_path() / ("dpga_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

inline std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace dpga::test
