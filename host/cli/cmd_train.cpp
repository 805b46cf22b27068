// `dpga train`: trains a policy variant on an annotated dataset (policy/trainer.h).
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/dataset.h"
#include "policy/trainer.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::cli {
namespace {

struct TrainArgs {
  std::string config, variant = "default", data, out, routing_per;
  int64_t steps = 0;
  uint64_t seed = 0;
  int threads = 0, checkpoint_every = 0, val_every = 10, val_episodes = 0, val_interval = 0, keep_every = 0;
  bool resume = false, json = false, quiet = false;
  int64_t kill_after = 0, term_after = 0;
  double keypoint_noise = 0;
  CLI::Option *steps_opt = nullptr, *seed_opt = nullptr, *ckpt_opt = nullptr, *routing_opt = nullptr,
              *kp_noise_opt = nullptr;
} args;

// SIGINT / SIGTERM: the trainer finishes its step, writes last.ckpt and returns; the handler is
// one-shot (SA_RESETHAND), so a second signal stops the process at once (the files are written
// atomically either way).
volatile std::sig_atomic_t stop_signal = 0;
void on_stop_signal(int sig) { stop_signal = sig; }

void install_stop_handlers() {
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void run_train() {
  namespace fs = std::filesystem;
  using namespace dpga::policy;
  policy::PolicyConfig cfg = PolicyConfig::load(args.config);
  const Variant variant = parse_variant(args.variant);
  require(fs::exists(args.data), "dataset '" + args.data + "' does not exist");
  require(args.val_every >= 0 && args.val_episodes >= 0, "--val-every / --val-episodes must not be negative");

  const std::string last = args.out + "/last.ckpt";
  Checkpoint resume_from;
  if (args.resume) {
    require(fs::exists(last), "nothing to resume: " + last + " does not exist");
    resume_from = load_checkpoint(last);
    // Unless given again, steps / seed / checkpoint interval / routing draw are the resumed run's.
    try {
      const auto& tr = resume_from.meta.at("config").at("train");
      if (!*args.routing_opt)
        cfg.loss.routing_per = resume_from.meta.at("config").at("loss").value("routing_per", std::string("slot"));
      if (!*args.kp_noise_opt)
        cfg.loss.keypoint_noise_px = resume_from.meta.at("config").at("loss").value("keypoint_noise_px", 0.0);
      if (!*args.steps_opt) cfg.train.steps = tr.at("steps").get<int>();
      if (!*args.seed_opt) cfg.train.seed = tr.at("seed").get<unsigned long long>();
      if (!*args.ckpt_opt) cfg.train.checkpoint_every = tr.at("checkpoint_every").get<int>();
    } catch (const nlohmann::json::exception& e) {
      throw Error("cannot resume from " + last + ": metadata is malformed (" + e.what() + ")");
    }
  } else {
    require(!fs::exists(last), "'" + args.out + "' already holds a training run (last.ckpt): pass --resume to continue it, or another --out");
  }
  if (*args.steps_opt) cfg.train.steps = static_cast<int>(args.steps);
  if (*args.seed_opt) cfg.train.seed = args.seed;
  if (*args.ckpt_opt) cfg.train.checkpoint_every = args.checkpoint_every;
  if (args.threads > 0) cfg.train.threads = args.threads;
  if (*args.routing_opt) cfg.loss.routing_per = args.routing_per;
  require_routing_per(cfg.loss.routing_per, "--routing-per");
  if (*args.kp_noise_opt) cfg.loss.keypoint_noise_px = args.keypoint_noise;
  require(std::isfinite(cfg.loss.keypoint_noise_px) && cfg.loss.keypoint_noise_px >= 0, "--keypoint-noise must be >= 0 px");
  require(cfg.train.steps > 0, "--steps must be positive");
  require(cfg.train.checkpoint_every > 0, "--checkpoint-every must be positive");
  require(cfg.train.threads > 0, "--threads must be positive");
  omp_set_num_threads(cfg.train.threads);

  std::vector<data::Episode> all = data::read_dataset(args.data);
  ValidationSplit split;
  split.every = args.val_every;
  split.last = args.val_episodes;
  const std::vector<int> held = split.held_out(static_cast<int>(all.size()));
  std::vector<data::Episode> train_eps, val_eps;
  for (int e = 0; e < static_cast<int>(all.size()); ++e) {
    const bool is_val = std::find(held.begin(), held.end(), e) != held.end();
    (is_val ? val_eps : train_eps).push_back(std::move(all[e]));
  }
  require(!train_eps.empty(), "no training episodes left after holding out " + std::to_string(held.size()) +
                                  " for validation (lower --val-episodes / --val-every)");
  const bool kp = variant_needs_annotation(variant);
  TrainingData train(train_eps, cfg, kp);
  std::unique_ptr<TrainingData> val;
  if (!val_eps.empty()) {
    val = std::make_unique<TrainingData>(val_eps, cfg, kp);
    val->set_normalizers(train.state_normalizer(), train.action_normalizer());
  }
  DataFacts facts;
  facts.data_hash = train.data_hash();
  facts.dataset_path = args.data;
  facts.split = split;
  facts.val_episodes = held;
  facts.action_mean = mean_action(train_eps, cfg.action_dim);

  fs::create_directories(args.out);
  check_writable_destination(last);
  TrainerOptions opt;
  opt.run_dir = args.out;
  opt.seed = cfg.train.seed;
  opt.threads = cfg.train.threads;
  opt.steps = cfg.train.steps;
  opt.checkpoint_every = cfg.train.checkpoint_every;
  require(args.keep_every >= 0, "--keep-every must be >= 0");
  opt.keep_every = args.keep_every;
  opt.val_every = args.val_interval;
  opt.progress = !args.quiet;
  opt.kill_after = args.kill_after;
  opt.term_after = args.term_after;
  opt.interrupt = &stop_signal;

  auto model = Model::create(cfg, variant, cfg.train.seed);
  Trainer trainer(*model, train, val.get(), facts, opt);
  install_default_batch_hook(trainer, variant);
  if (args.resume) trainer.resume(resume_from, last);
  const int64_t first = trainer.steps_done();
  if (!args.json && !args.quiet)
    std::fprintf(stderr, "train %s/%s: %d training windows (%zu episodes), %zu held out, %d params, %s step %lld of %d\n",
                 cfg.name.c_str(), variant_name(variant).c_str(), train.num_samples(), train_eps.size(), held.size(),
                 static_cast<int>(model->params().trainable_count()), args.resume ? "resuming at" : "starting at",
                 static_cast<long long>(first), cfg.train.steps);
  install_stop_handlers();
  trainer.run();
  if (trainer.interrupted()) {
    const int sig = stop_signal;
    std::fprintf(stderr, "dpga train: stopped by %s after step %lld of %d; %s/last.ckpt holds it: continue with --resume\n",
                 sig == SIGINT ? "SIGINT" : "SIGTERM", static_cast<long long>(trainer.steps_done()), cfg.train.steps,
                 args.out.c_str());
    std::fflush(stderr);
    std::raise(sig);  // the handler is reset: the process ends by the signal, as the caller expects
    return;
  }

  const auto& h = trainer.history();
  const LogRow& fin = h.back();
  double wall_this = fin.wall_s - (first > 0 && static_cast<size_t>(first) <= h.size() ? h[first - 1].wall_s : 0.0);
  const double sps = (trainer.steps_done() - first) / std::max(1e-9, wall_this);
  nlohmann::json j = {{"run_dir", args.out},
                      {"variant", variant_name(variant)},
                      {"steps", trainer.steps_done()},
                      {"resumed_from", first},
                      {"steps_per_s", sps},
                      {"samples_per_s", sps * cfg.train.batch_size},
                      {"final", {{"total", fin.total}, {"diff", fin.diff}, {"kp", fin.kp}, {"feat", fin.feat}, {"kl", fin.kl}}},
                      {"checkpoint", args.out + "/final.ckpt"},
                      {"log", args.out + "/log.csv"},
                      {"curves", args.out + "/loss.png"}};
  for (auto it = h.rbegin(); it != h.rend(); ++it)
    if (it->has_val()) {
      j["val"] = {{"step", it->step},        {"total", it->val_total}, {"diff", it->val_diff},
                  {"kp", it->val_kp},        {"feat", it->val_feat},   {"kl", it->val_kl}};
      break;
    }
  if (args.json)
    std::printf("%s\n", j.dump(2).c_str());
  else if (variant == Variant::kAct)  // its terms: L1 (in `diff`) and KL
    std::printf("trained %lld steps (%.2f steps/s, %.1f samples/s): loss %.4f (l1 %.4f, kl %.4f) -> %s\n",
                static_cast<long long>(trainer.steps_done()), sps, sps * cfg.train.batch_size, fin.total, fin.diff,
                fin.kl, (args.out + "/final.ckpt").c_str());
  else
    std::printf("trained %lld steps (%.2f steps/s, %.1f samples/s): loss %.4f (diff %.4f, kp %.4f, feat %.4f) -> %s\n",
                static_cast<long long>(trainer.steps_done()), sps, sps * cfg.train.batch_size, fin.total, fin.diff,
                fin.kp, fin.feat, (args.out + "/final.ckpt").c_str());
}

Command train_command("train", "train a policy variant on an annotated dataset (checkpoints, log.csv, loss.png)",
                      [](CLI::App& app) {
  app.add_option("--config", args.config, "model + training config (models/configs/*.json)")->required();
  app.add_option("--variant", args.variant,
                 "default | coord | no-routing | no-attn-sup | dp | mop-box | mop-point | act")->capture_default_str();
  app.add_option("--data", args.data, "annotated HDF5 dataset (dpga record + dpga annotate)")->required();
  app.add_option("--out", args.out, "run directory (log.csv, loss.png, last.ckpt, final.ckpt)")->required();
  args.steps_opt = app.add_option("--steps", args.steps, "total optimisation steps (default: config train.steps)");
  args.seed_opt = app.add_option("--seed", args.seed, "seed of initialisation, batches and noise (default: config)");
  app.add_option("--threads", args.threads, "OpenMP threads (default: config train.threads)");
  args.ckpt_opt = app.add_option("--checkpoint-every", args.checkpoint_every, "steps between checkpoints (default: config)");
  auto* ve = app.add_option("--val-every", args.val_every, "hold out every K-th episode for validation (0 = none)")
                 ->capture_default_str();
  app.add_option("--val-episodes", args.val_episodes, "hold out the last N episodes instead")->excludes(ve);
  app.add_option("--val-interval", args.val_interval, "steps between validations (default: at checkpoints)");
  args.routing_opt = app.add_option("--routing-per", args.routing_per,
                                    "slot | keypoint: what one randomized-routing draw covers (default: config "
                                    "loss.routing_per; docs/training.md)");
  args.kp_noise_opt = app.add_option("--keypoint-noise", args.keypoint_noise,
                                     "sigma px of Gaussian noise on the keypoint labels, fresh each step (the "
                                     "tracking-noise study; default: config loss.keypoint_noise_px, 0)");
  app.add_flag("--resume", args.resume, "continue from RUNDIR/last.ckpt (same config, variant, data, seed)");
  app.add_flag("--quiet", args.quiet, "no progress bar");
  app.add_option("--keep-every", args.keep_every,
                 "also keep RUNDIR/stepN.ckpt at every multiple N of this (0 = none, default): intermediate models");
  app.add_option("--kill-after", args.kill_after, "testing aid: SIGKILL this process right after step N")->group("");
  app.add_option("--term-after", args.term_after, "testing aid: SIGTERM this process right after step N")->group("");
  add_json_flag(app, args.json);
  app.callback(run_train);
}, 300);

}  // namespace
}  // namespace dpga::cli
