// `dpga quantize`: float checkpoint -> .dpga blob (+ C header) with a float-vs-integer report
// (docs/quantization.md). `--random-init SEED --config CFG` quantizes a randomly initialised
// model on synthetic frames (the shape-only model behind the golden vectors until a trained one
// exists).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/dataset.h"
#include "policy/checkpoint.h"
#include "policy/trainer.h"
#include "quant/model_blob.h"
#include "quant/quantize.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/progress.h"

namespace {

using namespace dpga;

struct Args {
  std::string ckpt, data, out, header, name = "kDpgaModel", config = "models/configs/m7.json", task, variant = "default";
  int calib = 48, heldout = 16, int16_select = 32, int16_max = fmt::kMaxWideTensors;
  double range_percentile = 100.0;
  long long random_init = -1;
  bool raw_weights = false, json = false, int16_all = false, unet_s16 = false;
  int sensitivity = 0;
} args;

// Observation windows (To frames ending at t, padded with the first frame) from the dataset.
std::vector<quant::PolicySample> windows(const std::vector<data::Episode>& eps, const policy::PolicyConfig& cfg,
                                         bool odd, int count) {
  std::vector<std::pair<int, int>> all;  // (episode, t)
  for (int e = 0; e < static_cast<int>(eps.size()); ++e)
    for (int t = 0; t < eps[e].num_steps(); ++t)
      if (eps.size() > 1 ? ((e % 2 == 1) == odd) : ((t % 2 == 1) == odd)) all.push_back({e, t});
  require(!all.empty(), "the dataset has no frames for the " + std::string(odd ? "held-out" : "calibration") + " split");
  std::vector<quant::PolicySample> out;
  const int n = std::min<int>(count, static_cast<int>(all.size()));
  for (int i = 0; i < n; ++i) {
    const auto [e, t] = all[static_cast<size_t>(i) * all.size() / n];
    const data::Episode& ep = eps[e];
    quant::PolicySample s;
    for (int o = 0; o < cfg.obs_horizon; ++o) {
      const int tt = std::max(0, t - (cfg.obs_horizon - 1 - o));
      std::vector<uint8_t> f;
      for (const std::string& cam : cfg.cameras) {
        int ci = -1;
        for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c)
          if (ep.cameras[c].name == cam) ci = c;
        require(ci >= 0, "the dataset has no camera '" + cam + "'");
        require(ep.cameras[ci].width == cfg.image_width && ep.cameras[ci].height == cfg.image_height,
                "the dataset's images are not " + std::to_string(cfg.image_width) + "x" + std::to_string(cfg.image_height));
        const uint8_t* p = ep.frame(ci, tt);
        f.insert(f.end(), p, p + static_cast<size_t>(cfg.image_width) * cfg.image_height * 3);
      }
      s.frames.push_back(std::move(f));
      for (int j = 0; j < cfg.state_dim; ++j) s.state.push_back(ep.joint_pos(tt, j));
      // mop-*: the annotated keypoints as marker positions (NaN = not annotated: no marker).
      std::vector<double> px;
      for (const std::string& cam : cfg.cameras)
        for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c) {
          if (ep.cameras[c].name != cam) continue;
          const int K = cfg.attention.keypoints_per_camera;
          const bool have = c < static_cast<int>(ep.camera_keypoints.size()) &&
                            ep.camera_keypoints[c].has_annotation() && ep.camera_keypoints[c].annotated.rows() > tt &&
                            ep.num_keypoints() == K;
          for (int k = 0; k < 2 * K; ++k)
            px.push_back(have && ep.camera_keypoints[c].valid(tt, k / 2, K) ? ep.camera_keypoints[c].annotated(tt, k)
                                                                            : std::nan(""));
        }
      s.marker_px.push_back(std::move(px));
    }
    out.push_back(std::move(s));
  }
  return out;
}

void run() {
  require(!args.out.empty(), "--out is required");
  check_writable_destination(args.out);
  std::unique_ptr<policy::PolicyNet<float>> net;
  policy::Normalizer sn, an;
  std::vector<quant::PolicySample> calib, held;
  std::vector<data::Episode> eps;
  std::string task = args.task;
  if (args.random_init >= 0) {
    require(args.ckpt.empty(), "--random-init and --ckpt are exclusive");
    const policy::PolicyConfig cfg = policy::PolicyConfig::load(args.config);
    const policy::Variant variant = policy::parse_variant(args.variant);
    quant::dims_of(cfg, variant);  // refuses variants without a format
    net = policy::make_policy_net<float>(cfg, variant, static_cast<uint64_t>(args.random_init));
    sn.min.assign(cfg.state_dim, -3.1416);
    sn.max.assign(cfg.state_dim, 3.1416);
    an = sn;
    if (task.empty()) task = "random";
  } else {
    require(!args.ckpt.empty(), "--ckpt (or --random-init) is required");
    require(!args.data.empty(), "--data is required with --ckpt (calibration frames)");
    const policy::Checkpoint ck = policy::load_checkpoint(args.ckpt);
    policy::PolicyConfig cfg;
    policy::Variant variant;
    try {
      cfg = policy::PolicyConfig::from_json(ck.meta.at("config"));
      variant = policy::parse_variant(ck.meta.at("variant").get<std::string>());
      sn = policy::Normalizer::from_json(ck.meta.at("state_normalizer"));
      an = policy::Normalizer::from_json(ck.meta.at("action_normalizer"));
    } catch (const nlohmann::json::exception& e) {
      throw Error(std::string("checkpoint metadata is malformed: ") + e.what());
    }
    quant::dims_of(cfg, variant);  // refuses variants without a format before any work
    net = policy::make_policy_net<float>(cfg, variant, 0);
    policy::load_weights(ck, args.raw_weights ? "param/" : "ema/", net->params());
    require(std::filesystem::exists(args.data), "dataset '" + args.data + "' does not exist");
    eps = data::read_dataset(args.data);
    require(!eps.empty(), "the dataset has no episodes");
    if (task.empty()) task = eps[0].task;
  }
  net->set_training(false);
  const policy::PolicyConfig& cfg = net->config();
  const fmt::Dims dims = quant::dims_of(cfg, net->variant());
  if (eps.empty()) {
    calib = quant::synthetic_samples(dims, args.calib, 1);
    held = quant::synthetic_samples(dims, args.heldout, 2);
  } else {
    calib = windows(eps, cfg, false, args.calib);
    held = windows(eps, cfg, true, args.heldout);
  }
  Progress bar("quantize", 3, !args.json);
  quant::WideOptions wide;
  wide.select_samples = args.int16_select;
  wide.max_tensors = args.int16_max;
  wide.unet_s16 = args.unet_s16;
  if (args.unet_s16) wide.select_samples = 0;
  if (args.int16_all) {  // every candidate int16, no measurement (experiments)
    require(!args.unet_s16, "--int16-all and --unet-int16 exclude each other");
    wide.fixed.assign(fmt::kMaxWideTensors, 0);
    for (int t = 0; t < 2 * fmt::unet::norm_chains(dims); ++t) wide.fixed[t] = 1;
  }
  quant::WideReport wide_report;
  quant::RangeMap ranges;
  quant::QuantizedModel m = quant::quantize_model(*net, sn, an, calib, task, args.range_percentile, wide, &wide_report, &ranges);
  if (!eps.empty()) {
    const data::Episode& e0 = eps[0];
    for (int c = 0; c < dims.cameras; ++c)
      for (const auto& cam : e0.cameras)
        if (cam.name == cfg.cameras[c])
          m.intrinsics_q16[c] = {static_cast<int32_t>(cam.fx * 65536), static_cast<int32_t>(cam.fy * 65536),
                                 static_cast<int32_t>(cam.cx * 65536), static_cast<int32_t>(cam.cy * 65536)};
    for (int c = 0; c < dims.cameras; ++c)
      for (int k = 0; k < dims.keypoints && k < e0.num_keypoints(); ++k) {
        m.keypoint_names[c * dims.keypoints + k] = e0.keypoints[k].name.substr(0, 15);
        m.keypoint_dynamic[c * dims.keypoints + k] = e0.keypoints[k].dynamic ? 1 : 0;
      }
  }
  bar.update(1, "calibrated");
  const std::vector<uint8_t> blob = quant::serialize_blob(m);
  write_file_atomically(args.out, blob);
  if (!args.header.empty()) quant::write_c_header(args.header, args.name, blob);
  bar.update(2, "written");
  const quant::QuantReport r = quant::compare_float_int(*net, sn, an, m, held, 1000, &ranges);
  bar.finish();
  std::vector<quant::SensitivityRow> sens;
  if (args.sensitivity > 0) {
    const std::vector<quant::PolicySample> part(held.begin(), held.begin() + std::min<size_t>(held.size(), args.sensitivity));
    sens = quant::unet_sensitivity(*net, sn, an, ranges, part, 1000, m.dims);
  }
  nlohmann::json j = {{"out", args.out},
                      {"bytes", blob.size()},
                      {"arena_bytes", fmt::arena_bytes(m.dims)},
                      {"variant", policy::variant_name(net->variant())},
                      {"calibration_samples", calib.size()},
                      {"report", r.to_json()},
                      {"int16_choice", wide_report.to_json()}};
  for (const quant::SensitivityRow& row : sens) j["sensitivity"][row.tensors] = row.action_rms;
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("wrote %s (%zu bytes, arena %u bytes)\n", args.out.c_str(), blob.size(), fmt::arena_bytes(m.dims));
    if (wide_report.samples > 0) {
      std::string chosen;
      for (const quant::WideCandidate& c : wide_report.candidates)
        if (c.chosen) chosen += (chosen.empty() ? "" : ", ") + c.name;
      std::printf("int16 tensors (measured on %d calibration samples: action RMS %.4f all int8 -> %.4f): %s\n",
                  wide_report.samples, wide_report.rms_int8, wide_report.rms_chosen, chosen.empty() ? "none" : chosen.c_str());
    }
    if (fmt::is_global_family(dims.variant))  // no keypoints to compare
      std::printf("float vs integer on %d held-out samples: keypoints n/a (%s), DDIM actions RMS %.4f normalized "
                  "(max %.4f; goal <= 0.03), first-step eps RMS %.4f\n",
                  r.samples, policy::variant_name(net->variant()).c_str(), r.action_rms, r.action_max, r.eps_rms_first);
    else
      std::printf("float vs integer on %d held-out samples: keypoints %.3f px mean (max %.3f; goal <= 1.0), "
                  "DDIM actions RMS %.4f normalized (max %.4f; goal <= 0.03), first-step eps RMS %.4f\n",
                  r.samples, r.kp_mean_px, r.kp_max_px, r.action_rms, r.action_max, r.eps_rms_first);
    std::printf("error split: the float sampler on the integer condition is %.4f RMS from the float one (the rest is "
                "the integer U-Net); condition |int - float| RMS image part %.4f, state part %.4f (int8 step %.4f)\n",
                r.action_rms_from_cond, r.cond_rms_image, r.cond_rms_state, r.cond_step);
    if (!sens.empty()) std::printf("sensitivity (float sampler, one U-Net tensor class on its integer grid, action RMS):\n");
    for (const quant::SensitivityRow& row : sens) std::printf("  %-18s %.4f\n", row.tensors.c_str(), row.action_rms);
  }
}

cli::Command quantize_command("quantize", "quantize a checkpoint into a .dpga model blob (+ C header)", [](CLI::App& app) {
  app.add_option("--ckpt", args.ckpt, "float checkpoint (RUN/last.ckpt)");
  app.add_option("--data", args.data, "dataset (.h5) for calibration and the held-out report");
  app.add_option("--out", args.out, "output .dpga file")->required();
  app.add_option("--header", args.header, "also write a C header with the blob");
  app.add_option("--name", args.name, "C array name in --header");
  app.add_option("--calib", args.calib, "calibration samples")->check(CLI::Range(1, 100000));
  app.add_option("--heldout", args.heldout, "held-out samples for the report")->check(CLI::Range(1, 100000));
  app.add_option("--random-init", args.random_init, "quantize a randomly initialised model (this seed) on synthetic frames");
  app.add_option("--config", args.config, "model config for --random-init");
  app.add_option("--variant", args.variant, "variant for --random-init (default, coord, ..., dp, mop-box, mop-point)");
  app.add_option("--task", args.task, "task name stored in the blob");
  app.add_option("--range-percentile", args.range_percentile,
                 "clip activation ranges to this central percentile of the calibration values (100 = min/max)")
      ->check(CLI::Range(50.0, 100.0));
  app.add_flag("--raw-weights", args.raw_weights, "use the raw weights instead of the EMA weights");
  app.add_option("--int16-select", args.int16_select,
                 "calibration samples on which the int8/int16 choice of the U-Net tensors is measured (0 = all int8)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--int16-max", args.int16_max, "at most this many int16 U-Net tensors (budget)")
      ->check(CLI::Range(0, fmt::kMaxWideTensors));
  app.add_option("--sensitivity", args.sensitivity,
                 "on this many held-out samples, the action RMS of each U-Net tensor class rounded alone")
      ->check(CLI::Range(0, 100000));
  app.add_flag("--unet-int16", args.unet_s16,
               "every U-Net activation int16 (int8 weights; docs/quantization.md: variants whose int8 U-Net misses 0.03)");
  app.add_flag("--int16-all", args.int16_all, "every U-Net GroupNorm / Mish output int16 (no measurement)");
  cli::add_json_flag(app, args.json);
  app.callback(run);
}, 40);

}  // namespace
