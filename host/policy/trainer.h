#pragma once
// The training loop behind `dpga train`: batches, per-step randomness, AdamW + cosine schedule
// with warmup, gradient clipping, EMA, validation, CSV log, loss curves, atomic checkpoints and
// exact resume.
//
// Exact resume without saved RNG state: every random draw of step s (the batch's sample ids,
// the diffusion timesteps, epsilon, the routing draws, the dropout seed) is a pure function of
// (seed, s) — counter-based streams nn::Rng(step_stream_seed(seed, s, purpose)). The sample ids
// come from one permutation per epoch of the flattened sample sequence j = s * B + b
// (epoch = j / N, position = j % N), so every window is used once per epoch and the batch of a
// step does not depend on which steps ran before it in this process.
//
// Checkpoint contents (checkpoint.h): tensors "param/<name>" (weights + buffers),
// "ema/<name>", "adam.m/<name>", "adam.v/<name>"; meta: format, config (effective, after CLI
// overrides), variant, data_hash (hex), seed, step, adam_t, ema_step, normalizers, action_mean
// (raw, training set: the constant baseline of offline evaluation), split, history (every
// logged row, so a resumed run rewrites log.csv exactly as an uninterrupted run wrote it),
// wall_s.
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nn/optim.h"
#include "policy/checkpoint.h"
#include "policy/model.h"

namespace dpga::policy {

// Purposes of the per-step streams (part of the checkpoint format's determinism: do not renumber).
enum class StreamPurpose : uint64_t { kEpochPermutation = 1, kTimesteps = 2, kNoise = 3, kRouting = 4, kDropout = 5,
                                      kValidation = 6, kKeypointNoise = 7, kLatent = 8 };

// Seed of the stream (seed, counter, purpose), SplitMix64-mixed so neighbouring counters are unrelated.
uint64_t step_stream_seed(uint64_t seed, uint64_t counter, StreamPurpose purpose);

// Sample ids of each step (see the file comment). Caches the current epoch's permutation.
class BatchSchedule {
 public:
  BatchSchedule(uint64_t seed, int num_samples, int batch_size);
  // ids[b] for step `step` (0-based), b in [0, batch_size).
  void batch_ids(int64_t step, std::vector<int>& ids);
  int num_samples() const { return n_; }
  int batch_size() const { return b_; }

 private:
  const std::vector<int>& permutation(int64_t epoch);
  uint64_t seed_;
  int n_, b_;
  int64_t cached_epoch_ = -1;
  std::vector<int> perm_;
};

// The randomness of step `step` for a batch of B samples (timesteps uniform in
// [0, train_steps), epsilon ~ N(0, 1), route_override ~ Bernoulli(routing_override_prob), one
// draw per slot or per keypoint as loss.routing_per says; with loss.keypoint_noise_px > 0 also
// N(0, 1) per keypoint label coordinate from its own stream, so the other draws do not change).
void draw_step_noise(const PolicyConfig& cfg, uint64_t seed, int64_t step, int B, StepNoise& out);
// Training only (validation keeps the clean labels): batch.keypoints += keypoint_noise_px *
// noise.keypoint_noise in pixels (u scaled by 2 / (W - 1), v by 2 / (H - 1), the units of
// pixel_to_unit), on the valid labels. No-op when the noise is empty.
void apply_keypoint_noise(const PolicyConfig& cfg, const StepNoise& noise, Batch& batch);

// One row of log.csv. Validation columns are NaN on rows without validation.
struct LogRow {
  int64_t step = 0;  // number of optimisation steps done (1-based)
  double lr = 0, total = 0, diff = 0, kp = 0, feat = 0, kl = 0, grad_norm = 0;
  double val_total, val_diff, val_kp, val_feat, val_kl;
  double wall_s = 0;  // cumulative training wall time, including before a resume
  LogRow();
  bool has_val() const;
};
std::string csv_header();
std::string csv_line(const LogRow& r);  // with trailing newline; NaN -> empty field
nlohmann::json history_to_json(const std::vector<LogRow>& rows);  // column-wise arrays
std::vector<LogRow> history_from_json(const nlohmann::json& j);

// Loss curves (training terms smoothed, validation total as points) as a PNG, written atomically.
void write_loss_png(const std::string& path, const std::vector<LogRow>& rows, const std::string& title);

// Which episodes are held out for validation (never trained on).
struct ValidationSplit {
  int every = 10;      // episodes e with e % every == every - 1 (0 = none)
  int last = 0;        // instead: the last `last` episodes (when > 0)
  std::vector<int> held_out(int num_episodes) const;
  nlohmann::json to_json() const;
};

struct TrainerOptions {
  std::string run_dir;          // log.csv, loss.png, last.ckpt, final.ckpt
  uint64_t seed = 0;            // batches and per-step noise (the model init seed is the same)
  int threads = 2;
  int64_t steps = 0;            // total optimisation steps (cfg.train.steps after overrides)
  int checkpoint_every = 500;
  int keep_every = 0;           // also keep RUN/stepN.ckpt at every multiple N of it (0 = none):
                                // a schedule's intermediate models, for evaluation
  int val_every = 0;            // steps between validations (0 = at checkpoints only)
  int val_batches = 4;          // validation windows = val_batches * batch size (at most all)
  bool progress = true;         // progress bar on stderr
  // Test aid for the resume test: the process sends itself SIGKILL right after this step
  // (0 = off), i.e. a real kill at a deterministic point.
  int64_t kill_after = 0;
  // Return from run() right after this step, with no final checkpoint, as an interrupted run
  // would leave the run directory (tests; 0 = off).
  int64_t stop_at = 0;
  // Checked after every step: once the flag it points at is non-zero (`dpga train`'s SIGINT /
  // SIGTERM handler sets it), run() writes last.ckpt for the step just done and returns, so a
  // stopped run loses no step (null = off).
  const volatile std::sig_atomic_t* interrupt = nullptr;
  // Test aid for the interruption test: the process sends itself SIGTERM right after this step.
  int64_t term_after = 0;
};

// Facts about the data a run was trained on (stored in checkpoints, checked on resume).
struct DataFacts {
  uint64_t data_hash = 0;
  std::string dataset_path;
  ValidationSplit split;
  std::vector<int> val_episodes;   // dataset indices held out
  std::vector<double> action_mean; // raw, over the training episodes' frames
};

// Mean raw action per dimension over every frame of `episodes`.
std::vector<double> mean_action(const std::vector<data::Episode>& episodes, int action_dim);

class Trainer {
 public:
  // `train` (and `val`, may be null) must outlive the trainer. The model is trained in place.
  Trainer(Model& model, const TrainingData& train, const TrainingData* val, const DataFacts& facts,
          const TrainerOptions& options);
  ~Trainer();

  // Continues from a checkpoint of the same config / variant / data (throws dpga::Error with one
  // line otherwise): weights, EMA, AdamW state, step, history; rewrites log.csv up to its step.
  void resume(const Checkpoint& ckpt, const std::string& from_path);
  // Trains up to options.steps (checkpoints, log, curves); writes final.ckpt at the end.
  // Throws dpga::Error on a non-finite batch / loss / gradient before touching the checkpoints.
  void run();
  // One optimisation step (exposed for tests and the benchmark): returns the logged row.
  LogRow step();

  int64_t steps_done() const { return step_; }
  // Whether run() returned at options.interrupt (last.ckpt holds steps_done(), no final.ckpt).
  bool interrupted() const { return interrupted_; }
  const PolicyConfig& config() const { return cfg_; }
  const std::vector<LogRow>& history() const { return history_; }
  Checkpoint make_checkpoint() const;
  void save(const std::string& path) const;
  // Validation loss (EMA weights, eval mode, fixed noise) on the held-out windows.
  LossTerms validate();

  // Called on every training batch before the forward (set by default for mop-*: markers at
  // the annotated keypoints, policy/markers.h).
  std::function<void(Batch&)> prepare_batch;

 private:
  void open_log(bool truncate_to_history);
  void append_log(const LogRow& r);
  // last.ckpt (+ loss.png) when `last` or `final`, final.ckpt too when `final`, stepN.ckpt when
  // `keep`: one snapshot of the state for all of them.
  void write_outputs(bool last, bool final, bool keep);

  Model& model_;
  const TrainingData& train_;
  const TrainingData* val_;
  DataFacts facts_;
  TrainerOptions opt_;
  PolicyConfig cfg_;
  nn::ParamList<float>& params_;
  std::unique_ptr<nn::AdamW<float>> adam_;
  std::unique_ptr<nn::Ema<float>> ema_;
  BatchSchedule schedule_;
  std::vector<int> ids_;
  Batch batch_;
  StepNoise noise_;
  int64_t step_ = 0;
  bool interrupted_ = false;
  double wall_offset_ = 0;
  std::vector<LogRow> history_;
  std::FILE* log_ = nullptr;
};

// The checks a resume performs, usable on their own: throws dpga::Error naming the first
// mismatch (config, variant, data hash, seed).
void check_checkpoint_matches(const nlohmann::json& meta, const PolicyConfig& cfg, Variant variant,
                              uint64_t data_hash, uint64_t seed);
// The effective config's JSON without the keys that may differ on resume (train.threads,
// train.checkpoint_every).
nlohmann::json comparable_config(const PolicyConfig& cfg);
std::string hex64(uint64_t v);

// Keypoint variants and mop-* (whose markers sit at the annotated keypoints) need annotated data.
bool variant_needs_annotation(Variant v);

// Sets trainer.prepare_batch for the variant: for mop-* draws the markers at the annotated
// keypoints (policy/markers.h) on the batch images; nothing for the other variants.
void install_default_batch_hook(Trainer& trainer, Variant variant);

// Loads a checkpoint's weights ("param/" or "ema/" prefix) into the model's parameters
// (throws dpga::Error on a missing tensor or a size mismatch).
void load_weights(const Checkpoint& ckpt, const std::string& prefix, nn::ParamList<float>& params);

}  // namespace dpga::policy
