// `dpga golden`: golden vectors of the host integer reference for a .dpga model
// (tests/golden/README.md), the input of the target library's bit-exactness tests.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "dpga_shared/crc32.h"
#include "quant/golden.h"
#include "data/dataset.h"
#include "quant/model_blob.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace {

using namespace dpga;

struct Args {
  std::string model, out, data;
  int episode = 0, start = 0, frames = 14;
  unsigned long long seed = 2026;
  bool json = false;
} args;

int32_t q16(double v) { return static_cast<int32_t>(std::lround(v * 65536.0)); }

// `frames` consecutive frames of one recorded episode, with their states and projected keypoints.
std::vector<quant::GoldenFrame> dataset_frames(const fmt::Dims& d) {
  const data::Episode ep = data::read_episode(args.data, args.episode);
  require(static_cast<int>(ep.cameras.size()) == d.cameras && ep.num_keypoints() == d.keypoints,
          "--data: episode " + std::to_string(args.episode) + " has " + std::to_string(ep.cameras.size()) +
              " cameras x " + std::to_string(ep.num_keypoints()) + " keypoints, the model " +
              std::to_string(d.cameras) + " x " + std::to_string(d.keypoints));
  for (const auto& cam : ep.cameras)
    require(cam.width == d.image_width && cam.height == d.image_height, "--data: camera size differs from the model's");
  require(args.start >= 0 && args.start + args.frames <= ep.num_steps(),
          "--data: episode " + std::to_string(args.episode) + " has " + std::to_string(ep.num_steps()) +
              " frames, need --start + --frames <= that");
  require(ep.joint_pos.cols() == d.state_dim, "--data: state width differs from the model's");
  std::vector<quant::GoldenFrame> out;
  const size_t image_bytes = static_cast<size_t>(d.image_width) * d.image_height * 3;
  for (int t = args.start; t < args.start + args.frames; ++t) {
    quant::GoldenFrame f;
    for (int c = 0; c < d.cameras; ++c) f.rgb.insert(f.rgb.end(), ep.frame(c, t), ep.frame(c, t) + image_bytes);
    for (int i = 0; i < d.state_dim; ++i) f.state_q16.push_back(q16(ep.joint_pos(t, i)));
    for (int c = 0; c < d.cameras; ++c)
      for (int k = 0; k < 2 * d.keypoints; ++k) f.label_px.push_back(q16(ep.camera_keypoints[c].truth(t, k)));
    out.push_back(std::move(f));
  }
  return out;
}

void run() {
  check_writable_destination(args.out);
  std::ifstream f(args.model, std::ios::binary);
  require(f.good(), "cannot open model '" + args.model + "'");
  const std::vector<uint8_t> blob((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const quant::QuantizedModel m = quant::parse_blob(blob.data(), blob.size());
  std::vector<quant::GoldenFrame> frames =
      args.data.empty() ? quant::synthetic_golden_frames(m.dims, args.frames, args.seed) : dataset_frames(m.dims);
  const quant::GoldenInputs in = quant::plan_golden_episodes(m.dims, std::move(frames), args.seed);
  const quant::GoldenSet g = quant::make_golden(m, blob, in);
  const std::vector<uint8_t> bytes = quant::serialize_golden(g);
  const int steps = static_cast<int>(g.at("meta/steps").values[0]);
  write_file_atomically(args.out, bytes);
  if (args.json)
    std::printf("%s\n", nlohmann::json({{"out", args.out}, {"bytes", bytes.size()}, {"episodes", in.episodes.size()}, {"steps", steps},
                                        {"model_crc32", crc32(blob.data(), blob.size())}}).dump(2).c_str());
  else
    std::printf("wrote %s (%zu bytes, %zu episodes, %d policy steps, %zu frames)\n", args.out.c_str(), bytes.size(),
                in.episodes.size(), steps, in.frames.size());
}

cli::Command golden_command("golden", "write golden vectors of the integer reference for a .dpga model", [](CLI::App& app) {
  app.add_option("--model", args.model, "the .dpga model")->required();
  app.add_option("--out", args.out, "output golden file")->required();
  app.add_option("--data", args.data, "take the frames from a recorded dataset (default: synthetic frames)");
  app.add_option("--episode", args.episode, "episode of --data")->check(CLI::NonNegativeNumber);
  app.add_option("--start", args.start, "first frame of --data's episode")->check(CLI::NonNegativeNumber);
  app.add_option("--frames", args.frames, "frames in the pool (>= 14)")->check(CLI::Range(14, 100));
  app.add_option("--seed", args.seed, "seed of clicks, noise seeds (and synthetic frames)");
  cli::add_json_flag(app, args.json);
  app.callback(run);
}, 45);

}  // namespace
