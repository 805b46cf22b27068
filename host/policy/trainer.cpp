#include "policy/trainer.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <numeric>

#include "nn/rng.h"
#include "policy/markers.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/plot.h"
#include "util/progress.h"

namespace dpga::policy {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kCheckpointFormat = 1;  // meta layout of trainer checkpoints (see trainer.h)

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
}  // namespace

uint64_t step_stream_seed(uint64_t seed, uint64_t counter, StreamPurpose purpose) {
  uint64_t s = seed ^ (static_cast<uint64_t>(purpose) * 0xA24BAED4963EE407ULL);
  uint64_t a = nn::splitmix64(s);
  s = a ^ (counter * 0x9FB21C651E98DF25ULL);
  return nn::splitmix64(s);
}

// ---------------------------------------------------------------------------------------------
// Batches and per-step noise

BatchSchedule::BatchSchedule(uint64_t seed, int num_samples, int batch_size) : seed_(seed), n_(num_samples), b_(batch_size) {
  require(num_samples > 0, "trainer: no training samples");
  require(batch_size > 0, "trainer: batch size must be positive");
}

const std::vector<int>& BatchSchedule::permutation(int64_t epoch) {
  if (epoch != cached_epoch_) {
    perm_.resize(n_);
    std::iota(perm_.begin(), perm_.end(), 0);
    nn::Rng rng(step_stream_seed(seed_, static_cast<uint64_t>(epoch), StreamPurpose::kEpochPermutation));
    for (int i = n_ - 1; i > 0; --i) std::swap(perm_[i], perm_[rng.below(static_cast<uint32_t>(i + 1))]);
    cached_epoch_ = epoch;
  }
  return perm_;
}

void BatchSchedule::batch_ids(int64_t step, std::vector<int>& ids) {
  ids.resize(b_);
  for (int b = 0; b < b_; ++b) {
    const int64_t j = step * b_ + b;
    ids[b] = permutation(j / n_)[j % n_];
  }
}

void draw_step_noise(const PolicyConfig& cfg, uint64_t seed, int64_t step, int B, StepNoise& out) {
  const uint64_t s = static_cast<uint64_t>(step);
  const int Ta = cfg.action_horizon, Da = cfg.action_dim;
  const int K = cfg.attention.keypoints_per_camera, C = cfg.num_cameras(), To = cfg.obs_horizon;
  nn::Rng rt(step_stream_seed(seed, s, StreamPurpose::kTimesteps));
  out.timesteps.resize(B);
  for (int& t : out.timesteps) t = static_cast<int>(rt.below(static_cast<uint32_t>(cfg.diffusion.train_steps)));
  nn::Rng rn(step_stream_seed(seed, s, StreamPurpose::kNoise));
  out.noise.resize(static_cast<size_t>(B) * Ta * Da);
  for (float& e : out.noise) e = static_cast<float>(rn.normal());
  nn::Rng rr(step_stream_seed(seed, s, StreamPurpose::kRouting));
  out.route_override.resize(static_cast<size_t>(B) * To * C * K);
  if (cfg.loss.routing_per == "keypoint") {
    // One draw per sample, camera and keypoint, copied to every observation frame ([B, To, C, K]).
    const size_t CK = static_cast<size_t>(C) * K;
    for (int b = 0; b < B; ++b)
      for (size_t i = 0; i < CK; ++i) {
        const uint8_t r = rr.uniform() < cfg.loss.routing_override_prob ? 1 : 0;
        for (int o = 0; o < To; ++o) out.route_override[(static_cast<size_t>(b) * To + o) * CK + i] = r;
      }
  } else {
    for (uint8_t& r : out.route_override) r = rr.uniform() < cfg.loss.routing_override_prob ? 1 : 0;
  }
  out.dropout_seed = step_stream_seed(seed, s, StreamPurpose::kDropout);
  out.keypoint_noise.clear();
  if (cfg.loss.keypoint_noise_px > 0) {
    nn::Rng rk(step_stream_seed(seed, s, StreamPurpose::kKeypointNoise));
    out.keypoint_noise.resize(static_cast<size_t>(B) * To * C * K * 2);
    for (float& e : out.keypoint_noise) e = static_cast<float>(rk.normal());
  }
  // A stream of its own, so drawing it changes none of the others (every earlier run's numbers).
  nn::Rng rl(step_stream_seed(seed, s, StreamPurpose::kLatent));
  out.latent.resize(static_cast<size_t>(B) * cfg.act.latent_dim);
  for (float& e : out.latent) e = static_cast<float>(rl.normal());
}

void apply_keypoint_noise(const PolicyConfig& cfg, const StepNoise& noise, Batch& batch) {
  if (noise.keypoint_noise.empty() || batch.keypoints.empty()) return;  // (dp has no labels)
  require(noise.keypoint_noise.size() == batch.keypoints.size() && batch.kp_valid.size() * 2 == batch.keypoints.size(),
          "trainer: keypoint noise does not match the batch's keypoints");
  const float su = static_cast<float>(cfg.loss.keypoint_noise_px * 2.0 / (cfg.image_width - 1));
  const float sv = static_cast<float>(cfg.loss.keypoint_noise_px * 2.0 / (cfg.image_height - 1));
  for (size_t i = 0; i < batch.kp_valid.size(); ++i)
    if (batch.kp_valid[i] > 0) {
      batch.keypoints[2 * i] += su * noise.keypoint_noise[2 * i];
      batch.keypoints[2 * i + 1] += sv * noise.keypoint_noise[2 * i + 1];
    }
}

// ---------------------------------------------------------------------------------------------
// Log rows, CSV, curves

LogRow::LogRow() : val_total(kNaN), val_diff(kNaN), val_kp(kNaN), val_feat(kNaN), val_kl(kNaN) {}
bool LogRow::has_val() const { return std::isfinite(val_total); }

std::string csv_header() {
  return "step,lr,total,diff,kp,feat,kl,grad_norm,val_total,val_diff,val_kp,val_feat,val_kl,wall_s\n";
}

std::string csv_line(const LogRow& r) {
  auto f = [](double v) -> std::string {
    if (!std::isfinite(v)) return "";
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
  };
  return std::to_string(r.step) + "," + f(r.lr) + "," + f(r.total) + "," + f(r.diff) + "," + f(r.kp) + "," + f(r.feat) +
         "," + f(r.kl) + "," + f(r.grad_norm) + "," + f(r.val_total) + "," + f(r.val_diff) + "," + f(r.val_kp) + "," +
         f(r.val_feat) + "," + f(r.val_kl) + "," + f(r.wall_s) + "\n";
}

nlohmann::json history_to_json(const std::vector<LogRow>& rows) {
  nlohmann::json j;
  std::vector<int64_t> step;
  constexpr int kCols = 13;
  std::vector<double> cols[kCols];
  for (const LogRow& r : rows) {
    step.push_back(r.step);
    const double v[kCols] = {r.lr,        r.total,     r.diff,     r.kp,       r.feat,       r.kl,    r.grad_norm,
                             r.val_total, r.val_diff,  r.val_kp,   r.val_feat, r.val_kl,     r.wall_s};
    for (int c = 0; c < kCols; ++c) cols[c].push_back(v[c]);
  }
  static const char* names[kCols] = {"lr",       "total",  "diff",     "kp",     "feat",     "kl",   "grad_norm",
                                     "val_total", "val_diff", "val_kp", "val_feat", "val_kl", "wall_s"};
  j["step"] = step;
  // JSON has no NaN: rows without validation store null.
  for (int c = 0; c < kCols; ++c) {
    nlohmann::json a = nlohmann::json::array();
    for (double v : cols[c]) a.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr));
    j[names[c]] = a;
  }
  return j;
}

std::vector<LogRow> history_from_json(const nlohmann::json& j) {
  std::vector<LogRow> rows;
  try {
    const auto& step = j.at("step");
    rows.resize(step.size());
    auto col = [&](const char* name, double LogRow::*m) {
      const auto& a = j.at(name);
      require(a.size() == rows.size(), std::string("checkpoint history: column ") + name + " has the wrong length");
      for (size_t i = 0; i < rows.size(); ++i) rows[i].*m = a[i].is_null() ? kNaN : a[i].get<double>();
    };
    for (size_t i = 0; i < rows.size(); ++i) rows[i].step = step[i].get<int64_t>();
    col("lr", &LogRow::lr), col("total", &LogRow::total), col("diff", &LogRow::diff), col("kp", &LogRow::kp);
    col("feat", &LogRow::feat), col("grad_norm", &LogRow::grad_norm), col("val_total", &LogRow::val_total);
    col("val_diff", &LogRow::val_diff), col("val_kp", &LogRow::val_kp), col("val_feat", &LogRow::val_feat);
    col("wall_s", &LogRow::wall_s);
    // Session 16 (act); a checkpoint from before has no KL columns: 0 where it trained, no validation.
    if (j.contains("kl")) col("kl", &LogRow::kl), col("val_kl", &LogRow::val_kl);
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("checkpoint history is malformed: ") + e.what());
  }
  return rows;
}

void write_loss_png(const std::string& path, const std::vector<LogRow>& rows, const std::string& title) {
  plot::LineChart c;
  c.title = title;
  c.x_label = "step";
  c.y_label = "loss (log)";
  c.log_y = true;
  std::vector<double> x, tot, dif, kp, feat, kl, vx, vy;
  for (const LogRow& r : rows) {
    x.push_back(static_cast<double>(r.step));
    tot.push_back(r.total), dif.push_back(r.diff), kp.push_back(r.kp), feat.push_back(r.feat), kl.push_back(r.kl);
    if (r.has_val()) vx.push_back(static_cast<double>(r.step)), vy.push_back(r.val_total);
  }
  const int w = std::max<int>(1, static_cast<int>(rows.size()) / 100);  // smooth over ~1% of the run
  auto sm = [&](const std::vector<double>& y) { return plot::moving_average(y, w); };
  c.series.push_back({"total", x, sm(tot)});
  c.series.push_back({"diff", x, sm(dif)});
  bool any_kp = false, any_feat = false, any_kl = false;
  for (size_t i = 0; i < rows.size(); ++i) any_kp |= kp[i] > 0, any_feat |= feat[i] > 0, any_kl |= kl[i] > 0;
  if (any_kp) c.series.push_back({"kp", x, sm(kp)});
  if (any_feat) c.series.push_back({"feat", x, sm(feat)});
  if (any_kl) c.series.push_back({"kl", x, sm(kl)});
  if (!vx.empty()) c.series.push_back({"val total (EMA)", vx, vy});
  plot::write_png(path, c);
}

// ---------------------------------------------------------------------------------------------
// Split, data facts

std::vector<int> ValidationSplit::held_out(int n) const {
  std::vector<int> out;
  if (last > 0) {
    for (int e = std::max(0, n - last); e < n; ++e) out.push_back(e);
  } else if (every > 0) {
    for (int e = every - 1; e < n; e += every) out.push_back(e);
  }
  return out;
}

nlohmann::json ValidationSplit::to_json() const { return {{"every", every}, {"last", last}}; }

std::vector<double> mean_action(const std::vector<data::Episode>& episodes, int action_dim) {
  std::vector<double> sum(action_dim, 0.0);
  int64_t n = 0;
  for (const auto& ep : episodes)
    for (int t = 0; t < ep.actions.rows(); ++t, ++n)
      for (int i = 0; i < action_dim; ++i) sum[i] += ep.actions(t, i);
  for (double& s : sum) s = n > 0 ? s / n : 0.0;
  return sum;
}

std::string hex64(uint64_t v) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json comparable_config(const PolicyConfig& cfg) {
  nlohmann::json j = cfg.to_json();
  j["train"].erase("threads");           // bitwise determinism holds per thread count; allowed to change
  j["train"].erase("checkpoint_every");  // does not change the training
  return j;
}

void check_checkpoint_matches(const nlohmann::json& meta, const PolicyConfig& cfg, Variant variant, uint64_t data_hash,
                              uint64_t seed) {
  try {
    require(meta.value("format", 0) == kCheckpointFormat, "checkpoint is not a trainer checkpoint of this version");
    PolicyConfig theirs = PolicyConfig::from_json(meta.at("config"));
    if (comparable_config(theirs) != comparable_config(cfg)) {
      // Name the first differing key, so the user sees what changed.
      auto diff = nlohmann::json::diff(comparable_config(theirs), comparable_config(cfg));
      std::string where = diff.empty() ? "?" : diff[0].value("path", "?");
      throw Error("checkpoint was trained with another config (" + theirs.name + ", differs at " + where + ")");
    }
    const std::string v = meta.at("variant").get<std::string>();
    require(v == variant_name(variant), "checkpoint is of variant '" + v + "', not '" + variant_name(variant) + "'");
    const std::string h = meta.at("data_hash").get<std::string>();
    require(h == hex64(data_hash), "checkpoint was trained on other data (data hash " + h + ", this dataset " + hex64(data_hash) + ")");
    const uint64_t s = meta.at("seed").get<uint64_t>();
    require(s == seed, "checkpoint was trained with seed " + std::to_string(s) + ", not " + std::to_string(seed));
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("checkpoint metadata is malformed: ") + e.what());
  }
}

void load_weights(const Checkpoint& ckpt, const std::string& prefix, nn::ParamList<float>& params) {
  for (const auto& r : params.items()) {
    const NamedTensor& t = ckpt.at(prefix + r.name);
    require(t.data.size() == r.p->value.size(),
            "checkpoint tensor '" + prefix + r.name + "' has " + std::to_string(t.data.size()) + " values, the model " +
                std::to_string(r.p->value.size()));
    r.p->value.data = t.data;
  }
}

// ---------------------------------------------------------------------------------------------
// Trainer

namespace {
// BatchNorm affine parameters are copied, not averaged, by Diffusion Policy's EMAModel. They are
// the Weight/NoDecay entries "<prefix>.weight|bias" of a module that also has "<prefix>.running_mean".
std::vector<bool> batchnorm_affine(const nn::ParamList<float>& params) {
  std::vector<bool> out(params.size(), false);
  std::vector<std::string> names;
  for (const auto& r : params.items()) names.push_back(r.name);
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    size_t dot = n.rfind('.');
    if (dot == std::string::npos) continue;
    std::string leaf = n.substr(dot + 1), prefix = n.substr(0, dot);
    if (leaf != "weight" && leaf != "bias") continue;
    out[i] = std::find(names.begin(), names.end(), prefix + ".running_mean") != names.end();
  }
  return out;
}

NamedTensor tensor_of(const std::string& name, const std::vector<int>& shape, const std::vector<float>& data) {
  NamedTensor t;
  t.name = name;
  for (int d : shape) t.dims.push_back(static_cast<uint64_t>(d));
  t.data = data;
  return t;
}

void copy_into(const NamedTensor& t, std::vector<float>& dst, const std::string& what) {
  require(t.data.size() == dst.size(), "checkpoint tensor '" + t.name + "' does not fit " + what);
  dst = t.data;
}
}  // namespace

Trainer::Trainer(Model& model, const TrainingData& train, const TrainingData* val, const DataFacts& facts,
                 const TrainerOptions& options)
    : model_(model),
      train_(train),
      val_(val),
      facts_(facts),
      opt_(options),
      cfg_(model.config()),
      params_(model.params()),
      schedule_(options.seed, train.num_samples(), model.config().train.batch_size) {
  require(opt_.steps > 0, "trainer: the number of steps must be positive");
  require(opt_.checkpoint_every > 0, "trainer: checkpoint_every must be positive");
  require(opt_.keep_every >= 0, "trainer: keep_every must be >= 0");
  require(opt_.threads > 0, "trainer: threads must be positive");
  omp_set_num_threads(opt_.threads);
  params_.check_unique_names();
  nn::AdamWConfig ac;
  ac.lr = cfg_.train.lr;
  ac.weight_decay = cfg_.train.weight_decay;
  ac.beta1 = 0.95;  // Diffusion Policy's betas
  ac.beta2 = 0.999;
  ac.eps = 1e-8;
  ac.decay_all = true;  // torch.optim.AdamW(model.parameters()) decays every parameter
  adam_ = std::make_unique<nn::AdamW<float>>(params_, ac);
  nn::EmaConfig ec;
  ec.power = cfg_.train.ema_power;
  ec.max_value = cfg_.train.ema_max;
  ema_ = std::make_unique<nn::Ema<float>>(params_, ec, batchnorm_affine(params_));
  model_.set_training(true);
}

Trainer::~Trainer() {
  if (log_) std::fclose(log_);
}

Checkpoint Trainer::make_checkpoint() const {
  Checkpoint c;
  c.meta["format"] = kCheckpointFormat;
  c.meta["config"] = cfg_.to_json();
  c.meta["variant"] = variant_name(model_.variant());
  c.meta["data_hash"] = hex64(facts_.data_hash);
  c.meta["dataset"] = facts_.dataset_path;
  c.meta["split"] = facts_.split.to_json();
  c.meta["val_episodes"] = facts_.val_episodes;
  c.meta["action_mean"] = facts_.action_mean;
  c.meta["seed"] = opt_.seed;
  c.meta["step"] = step_;
  c.meta["adam_t"] = adam_->t;
  c.meta["ema_step"] = ema_->optimization_step;
  c.meta["state_normalizer"] = train_.state_normalizer().to_json();
  c.meta["action_normalizer"] = train_.action_normalizer().to_json();
  c.meta["history"] = history_to_json(history_);
  c.meta["wall_s"] = history_.empty() ? 0.0 : history_.back().wall_s;
  const auto& items = params_.items();
  for (size_t i = 0; i < items.size(); ++i) {
    const auto& p = *items[i].p;
    c.tensors.push_back(tensor_of("param/" + items[i].name, p.value.shape, p.value.data));
    c.tensors.push_back(tensor_of("ema/" + items[i].name, p.value.shape, ema_->averaged[i].data));
    if (p.kind == nn::ParamKind::Buffer) continue;
    c.tensors.push_back(tensor_of("adam.m/" + items[i].name, p.value.shape, adam_->m[i]));
    c.tensors.push_back(tensor_of("adam.v/" + items[i].name, p.value.shape, adam_->v[i]));
  }
  return c;
}

void Trainer::save(const std::string& path) const { save_checkpoint(path, make_checkpoint()); }

void Trainer::resume(const Checkpoint& ckpt, const std::string& from_path) {
  try {
    check_checkpoint_matches(ckpt.meta, cfg_, model_.variant(), facts_.data_hash, opt_.seed);
  } catch (const Error& e) {
    throw Error("cannot resume from " + from_path + ": " + e.what());
  }
  const int64_t step = ckpt.meta.at("step").get<int64_t>();
  require(step <= opt_.steps, "cannot resume from " + from_path + ": it is at step " + std::to_string(step) +
                                  ", past the requested " + std::to_string(opt_.steps) + " steps");
  load_weights(ckpt, "param/", params_);
  const auto& items = params_.items();
  for (size_t i = 0; i < items.size(); ++i) {
    copy_into(ckpt.at("ema/" + items[i].name), ema_->averaged[i].data, "the EMA of " + items[i].name);
    if (items[i].p->kind == nn::ParamKind::Buffer) continue;
    copy_into(ckpt.at("adam.m/" + items[i].name), adam_->m[i], "AdamW state");
    copy_into(ckpt.at("adam.v/" + items[i].name), adam_->v[i], "AdamW state");
  }
  adam_->t = ckpt.meta.at("adam_t").get<int64_t>();
  ema_->optimization_step = ckpt.meta.at("ema_step").get<int64_t>();
  history_ = history_from_json(ckpt.meta.at("history"));
  require(history_.empty() || history_.back().step == step, "checkpoint history does not end at its step");
  step_ = step;
  wall_offset_ = ckpt.meta.value("wall_s", 0.0);
  open_log(true);
}

void Trainer::open_log(bool truncate_to_history) {
  if (opt_.run_dir.empty()) return;
  const std::string path = opt_.run_dir + "/log.csv";
  if (log_) std::fclose(log_);
  // The log is rewritten from the in-memory history (the checkpoint's on resume), atomically, so
  // rows a killed run wrote after its last checkpoint disappear and the file equals an
  // uninterrupted run's; later rows are appended and flushed one by one.
  std::string text = csv_header();
  if (truncate_to_history)
    for (const LogRow& r : history_) text += csv_line(r);
  write_file_atomically(path, text);
  log_ = std::fopen(path.c_str(), "a");
  require(log_ != nullptr, "cannot append to " + path);
}

void Trainer::append_log(const LogRow& r) {
  if (!log_) return;
  const std::string line = csv_line(r);
  std::fputs(line.c_str(), log_);
  std::fflush(log_);
}

LossTerms Trainer::validate() {
  LossTerms sum;
  if (!val_ || val_->num_samples() == 0) {
    sum.total = sum.diff = sum.kp = sum.feat = sum.kl = kNaN;
    return sum;
  }
  // EMA weights (what evaluation deploys), eval mode, the same windows and noise every time.
  std::vector<std::vector<float>> backup;
  for (const auto& r : params_.items()) backup.push_back(r.p->value.data);
  ema_->copy_to(params_);
  model_.set_training(false);
  const int B = cfg_.train.batch_size, n = std::min(val_->num_samples(), opt_.val_batches * B);
  // Evenly spaced windows over the held-out episodes.
  std::vector<int> ids;
  Batch vb;
  StepNoise vn;
  int batches = 0;
  for (int start = 0; start < n; start += B, ++batches) {
    const int m = std::min(B, n - start);
    ids.resize(m);
    for (int b = 0; b < m; ++b) ids[b] = static_cast<int>(static_cast<int64_t>(start + b) * val_->num_samples() / n);
    val_->fill(ids.data(), m, vb);
    if (prepare_batch) prepare_batch(vb);
    draw_step_noise(cfg_, step_stream_seed(opt_.seed, 0, StreamPurpose::kValidation), batches, m, vn);
    LossTerms t = model_.loss(vb, vn);
    sum.total += t.total * m, sum.diff += t.diff * m, sum.kp += t.kp * m, sum.feat += t.feat * m, sum.kl += t.kl * m;
  }
  sum.total /= n, sum.diff /= n, sum.kp /= n, sum.feat /= n, sum.kl /= n;
  for (size_t i = 0; i < backup.size(); ++i) params_[i].p->value.data = backup[i];
  model_.set_training(true);
  return sum;
}

LogRow Trainer::step() {
  const int64_t s = step_;  // 0-based index of this step
  schedule_.batch_ids(s, ids_);
  train_.fill(ids_.data(), static_cast<int>(ids_.size()), batch_);
  draw_step_noise(cfg_, opt_.seed, s, batch_.B, noise_);
  apply_keypoint_noise(cfg_, noise_, batch_);  // before the MOP markers, which are drawn from the labels
  if (prepare_batch) prepare_batch(batch_);
  if (!all_finite(batch_.images) || !all_finite(batch_.state) || !all_finite(batch_.actions) ||
      !all_finite(batch_.keypoints))
    throw Error("non-finite value (NaN/Inf) in the training batch of step " + std::to_string(s + 1) +
                " (images, state, actions or keypoints of the dataset); stopped, checkpoints untouched");
  const double lr = nn::cosine_schedule_with_warmup(s, cfg_.train.warmup_steps, opt_.steps, cfg_.train.lr);
  params_.zero_grad();
  const LossTerms t = model_.forward_backward(batch_, noise_);
  if (!std::isfinite(t.total))
    throw Error("the loss became non-finite at step " + std::to_string(s + 1) + " (total " + std::to_string(t.total) +
                "); stopped, checkpoints untouched");
  const double gnorm = nn::clip_grad_norm(params_, cfg_.train.grad_clip);
  if (!std::isfinite(gnorm))
    throw Error("the gradient became non-finite at step " + std::to_string(s + 1) + "; stopped, checkpoints untouched");
  adam_->step(lr);
  ema_->step();
  ++step_;
  LogRow r;
  r.step = step_;
  r.lr = lr;
  r.total = t.total, r.diff = t.diff, r.kp = t.kp, r.feat = t.feat, r.kl = t.kl, r.grad_norm = gnorm;
  return r;
}

void Trainer::write_outputs(bool last, bool final, bool keep) {
  if (opt_.run_dir.empty() || !(last || final || keep)) return;
  // One snapshot for every file of this step (the weights and optimizer state copied once).
  const Checkpoint ckpt = make_checkpoint();
  if (last || final) save_checkpoint(opt_.run_dir + "/last.ckpt", ckpt);
  if (final) save_checkpoint(opt_.run_dir + "/final.ckpt", ckpt);
  if (keep) save_checkpoint(opt_.run_dir + "/step" + std::to_string(step_) + ".ckpt", ckpt);
  if ((last || final) && !history_.empty())
    write_loss_png(opt_.run_dir + "/loss.png", history_, cfg_.name + " / " + variant_name(model_.variant()));
}

bool variant_needs_annotation(Variant v) {
  return variant_uses_keypoints(v) || v == Variant::kMopBox || v == Variant::kMopPoint;
}

void install_default_batch_hook(Trainer& trainer, Variant variant) {
  trainer.prepare_batch = nullptr;
  if (variant == Variant::kMopBox || variant == Variant::kMopPoint) {
    const PolicyConfig cfg = trainer.config();
    const MarkerKind kind = marker_kind(variant);
    trainer.prepare_batch = [cfg, kind](Batch& b) { apply_markers(b, cfg, kind); };
  }
}

void Trainer::run() {
  if (!opt_.run_dir.empty() && !log_) open_log(false);
  omp_set_num_threads(opt_.threads);
  model_.set_training(true);
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t first = step_;
  Progress bar("train", opt_.steps - first, opt_.progress);
  const int val_every = opt_.val_every > 0 ? opt_.val_every : opt_.checkpoint_every;
  bool keep_final = false;  // whether the step just run is one of keep_every's multiples
  while (step_ < opt_.steps) {
    LogRow r = step();
    if (val_ && val_->num_samples() > 0 && (step_ % val_every == 0 || step_ == opt_.steps)) {
      LossTerms v = validate();
      r.val_total = v.total, r.val_diff = v.diff, r.val_kp = v.kp, r.val_feat = v.feat, r.val_kl = v.kl;
    }
    r.wall_s = wall_offset_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    history_.push_back(r);
    append_log(r);
    keep_final = opt_.keep_every > 0 && step_ % opt_.keep_every == 0;
    if (step_ < opt_.steps) write_outputs(step_ % opt_.checkpoint_every == 0, false, keep_final);
    if (opt_.kill_after > 0 && step_ == opt_.kill_after) std::raise(SIGKILL);
    if (opt_.stop_at > 0 && step_ == opt_.stop_at) return;
    if (opt_.term_after > 0 && step_ == opt_.term_after) std::raise(SIGTERM);
    if (opt_.interrupt && *opt_.interrupt && step_ < opt_.steps) {
      if (step_ % opt_.checkpoint_every != 0) write_outputs(true, false, false);  // else written above
      interrupted_ = true;
      return;
    }
    char msg[160];
    const double rate = (step_ - first) / std::max(1e-9, r.wall_s - wall_offset_);
    if (model_.variant() == Variant::kAct)  // its terms: L1 (in `diff`) and KL
      std::snprintf(msg, sizeof msg, "%.2f steps/s  loss %.4f  l1 %.4f  kl %.4f  lr %.2e", rate, r.total, r.diff, r.kl,
                    r.lr);
    else
      std::snprintf(msg, sizeof msg, "%.2f steps/s  loss %.4f  diff %.4f  kp %.4f  feat %.4f  lr %.2e", rate, r.total,
                    r.diff, r.kp, r.feat, r.lr);
    bar.update(step_ - first, msg);
  }
  write_outputs(true, true, keep_final && step_ == opt_.steps);  // the last step's kept copy too
  bar.finish();
}

}  // namespace dpga::policy
