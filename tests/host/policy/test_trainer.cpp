// Trainer mechanics (batches, per-step noise, log, checkpoints, exact resume, bad input) on a
// small linear test model, so these run in milliseconds and do not depend on the real networks
// (test_train_cli.cpp / test_float_policy.cpp cover those end to end).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "nn/rng.h"
#include "policy/trainer.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/plot.h"

using namespace dpga;
using namespace dpga::policy;
namespace fs = std::filesystem;

namespace {

PolicyConfig tiny_config() {
  PolicyConfig c = PolicyConfig::load("models/configs/m7.json");
  c.image_width = 16;
  c.image_height = 16;
  c.backbone.stage_widths = {8};
  c.train.batch_size = 4;
  c.train.warmup_steps = 3;
  c.train.lr = 1e-2;
  return c;
}

data::Episode make_episode(int T, double offset) {
  data::Episode ep;
  ep.task = "ring";
  sim::Camera cam;
  cam.name = "front";
  cam.width = cam.height = 16;
  ep.cameras = {cam};
  ep.keypoints = {{"dyn", true}, {"stat", false}};
  ep.time.resize(T);
  ep.joint_pos.resize(T, 7);
  ep.actions.resize(T, 7);
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < 7; ++i) {
      ep.joint_pos(t, i) = offset + std::sin(0.3 * t + i);
      ep.actions(t, i) = offset + std::sin(0.3 * (t + 1) + i);
    }
  ep.rgb = {std::vector<uint8_t>(static_cast<size_t>(T) * 16 * 16 * 3, 128)};
  ep.camera_keypoints = {data::CameraKeypoints{}};
  return ep;
}

// A linear denoiser stand-in: eps_hat = W [state; 1] + c * t + r * (#override routes), with a
// running-mean buffer, so every piece of per-step randomness (batch, timesteps, noise, routing)
// and every kind of state (weights, buffer, AdamW moments, EMA) changes the losses.
class LinearTestModel final : public Model {
 public:
  explicit LinearTestModel(const PolicyConfig& cfg, uint64_t seed) : cfg_(cfg) {
    const int out = cfg.action_horizon * cfg.action_dim, in = cfg.obs_horizon * cfg.state_dim + 1;
    w_.init_shape({out, in}, nn::ParamKind::Weight);
    c_.init_shape({out}, nn::ParamKind::NoDecay);
    stat_.init_shape({in}, nn::ParamKind::Buffer);
    uint64_t s = seed + 1;
    for (float& v : w_.value.data) v = static_cast<float>(static_cast<int64_t>(nn::splitmix64(s) % 2001) - 1000) * 1e-4f;
    list_.add("lin.weight", w_);
    list_.add("lin.time", c_);
    list_.add("lin.running_mean", stat_);
  }
  const PolicyConfig& config() const override { return cfg_; }
  Variant variant() const override { return Variant::kDp; }
  nn::ParamList<float>& params() override { return list_; }
  void set_training(bool on) override { training_ = on; }
  LossTerms forward_backward(const Batch& b, const StepNoise& n) override { return run(b, n, true); }
  LossTerms loss(const Batch& b, const StepNoise& n) override { return run(b, n, false); }
  void encode_frame(const float*, FrameEncoding& out) override { out.features.assign(1, 0.f); }
  void condition(const FrameEncoding*, const float*, const FrameOverride*, float*) override {}
  int cond_dim() const override { return 1; }
  void predict_eps(const float*, int, const float*, float* eps) override { eps[0] = 0; }
  StageTimes stage_times() const override { return {}; }
  void reset_stage_times() override {}

 private:
  LossTerms run(const Batch& b, const StepNoise& n, bool grad) {
    const int out = w_.value.dim(0), in = w_.value.dim(1), Ds = cfg_.obs_horizon * cfg_.state_dim;
    const int routes = static_cast<int>(n.route_override.size() / b.B);
    double sum = 0;
    std::vector<float> x(in);
    for (int s = 0; s < b.B; ++s) {
      for (int k = 0; k < Ds; ++k) x[k] = b.state[s * Ds + k];
      x[Ds] = 1.f;
      if (training_)
        for (int k = 0; k < in; ++k) stat_.value[k] = 0.9f * stat_.value[k] + 0.1f * x[k];
      int r = 0;
      for (int q = 0; q < routes; ++q) r += n.route_override[s * routes + q];
      for (int j = 0; j < out; ++j) {
        double pred = c_.value[j] * n.timesteps[s] * 0.01 + 0.01 * r;
        for (int k = 0; k < in; ++k) pred += w_.value[j * in + k] * x[k];
        const double target = n.noise[s * out + j] * 0.1 + b.actions[s * out + j];
        const double e = pred - target;
        sum += e * e;
        if (grad) {
          const float g = static_cast<float>(2 * e / (b.B * out));
          for (int k = 0; k < in; ++k) w_.grad[j * in + k] += g * x[k];
          c_.grad[j] += g * n.timesteps[s] * 0.01f;
        }
      }
    }
    LossTerms t;
    t.diff = t.total = sum / (b.B * out);
    return t;
  }
  PolicyConfig cfg_;
  nn::Parameter<float> w_, c_, stat_;
  nn::ParamList<float> list_;
  bool training_ = true;
};

struct Fixture {
  PolicyConfig cfg = tiny_config();
  std::vector<data::Episode> eps{make_episode(20, 0), make_episode(24, 0.5), make_episode(18, -0.3)};
  std::vector<data::Episode> val_eps{make_episode(20, 0.2)};
  TrainingData train{eps, cfg, false};
  TrainingData val{val_eps, cfg, false};
  DataFacts facts;
  Fixture() {
    val.set_normalizers(train.state_normalizer(), train.action_normalizer());
    facts.data_hash = train.data_hash();
    facts.action_mean = mean_action(eps, 7);
    facts.val_episodes = {3};
  }
  TrainerOptions options(const std::string& dir, int64_t steps) const {
    TrainerOptions o;
    o.run_dir = dir;
    o.seed = 11;
    o.threads = 1;
    o.steps = steps;
    o.checkpoint_every = 4;
    o.progress = false;
    return o;
  }
};

std::string temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("dpga_test_trainer_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// log.csv without the wall-time column (the only one that may differ between runs).
std::vector<std::string> log_without_wall(const std::string& path) {
  std::vector<std::string> rows;
  std::stringstream ss(read_text(path));
  std::string line;
  while (std::getline(ss, line)) rows.push_back(line.substr(0, line.rfind(',')));
  return rows;
}

}  // namespace

TEST(BatchSchedule, EveryWindowOncePerEpochAndStateless) {
  BatchSchedule seq(5, 10, 4);  // 10 samples, batch 4: epochs straddle batches
  std::vector<int> ids, all;
  for (int s = 0; s < 5; ++s) {
    seq.batch_ids(s, ids);
    all.insert(all.end(), ids.begin(), ids.end());
  }
  for (int e = 0; e < 2; ++e) {
    std::multiset<int> epoch(all.begin() + 10 * e, all.begin() + 10 * (e + 1));
    for (int i = 0; i < 10; ++i) EXPECT_EQ(epoch.count(i), 1u) << "epoch " << e << " sample " << i;
  }
  // A fresh schedule asked for step 3 directly (as after a resume) gives the same batch.
  BatchSchedule fresh(5, 10, 4);
  std::vector<int> direct;
  fresh.batch_ids(3, direct);
  EXPECT_EQ(direct, std::vector<int>(all.begin() + 12, all.begin() + 16));
  // Another seed, another order; consecutive epochs are shuffled differently.
  BatchSchedule other(6, 10, 4);
  other.batch_ids(0, direct);
  EXPECT_NE(direct, std::vector<int>(all.begin(), all.begin() + 4));
  EXPECT_NE(std::vector<int>(all.begin(), all.begin() + 10), std::vector<int>(all.begin() + 10, all.begin() + 20));
}

TEST(StepNoise, DeterministicPerStepAndDistributed) {
  PolicyConfig cfg = tiny_config();
  cfg.loss.routing_override_prob = 0.3;
  StepNoise a, b, c;
  draw_step_noise(cfg, 3, 17, 64, a);
  draw_step_noise(cfg, 3, 17, 64, b);
  draw_step_noise(cfg, 3, 18, 64, c);
  EXPECT_EQ(a.timesteps, b.timesteps);
  EXPECT_EQ(a.noise, b.noise);
  EXPECT_EQ(a.route_override, b.route_override);
  EXPECT_EQ(a.dropout_seed, b.dropout_seed);
  EXPECT_NE(a.noise, c.noise);
  EXPECT_NE(a.dropout_seed, c.dropout_seed);
  ASSERT_EQ(a.noise.size(), 64u * 16 * 7);
  ASSERT_EQ(a.route_override.size(), 64u * 2 * 1 * 2);
  // act's latent draw: [B, latent_dim], per step, its own stream (not the diffusion noise's).
  ASSERT_EQ(a.latent.size(), 64u * cfg.act.latent_dim);
  EXPECT_EQ(a.latent, b.latent);
  EXPECT_NE(a.latent, c.latent);
  EXPECT_FALSE(std::equal(a.latent.begin(), a.latent.end(), a.noise.begin()));
  // Moments over many steps.
  double sum = 0, sq = 0, routes = 0, tsum = 0;
  int64_t n = 0, nr = 0, nt = 0;
  std::vector<int> hits(cfg.diffusion.train_steps, 0);
  for (int s = 0; s < 200; ++s) {
    draw_step_noise(cfg, 3, s, 64, a);
    for (float e : a.noise) sum += e, sq += e * e, ++n;
    for (uint8_t r : a.route_override) routes += r, ++nr;
    for (int t : a.timesteps) {
      ASSERT_GE(t, 0);
      ASSERT_LT(t, cfg.diffusion.train_steps);
      ++hits[t], tsum += t, ++nt;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
  EXPECT_NEAR(routes / nr, 0.3, 0.02);
  EXPECT_NEAR(tsum / nt, 49.5, 1.5);
  for (int h : hits) EXPECT_GT(h, 0);
}

// routing_per "keypoint": a keypoint's route is the same in every observation frame, so "all
// overridden" (what a rollout corrected at every keypoint feeds) is drawn with p^(C K), not
// p^(To C K). The other streams are the slot mode's.
TEST(StepNoise, RoutingPerKeypointSharesTheDrawAcrossFrames) {
  PolicyConfig cfg = tiny_config();  // To = 2, C = 1, K = 2
  cfg.loss.routing_override_prob = 0.5;
  PolicyConfig per_keypoint = cfg;
  per_keypoint.loss.routing_per = "keypoint";
  const int B = 64, To = cfg.obs_horizon, CK = cfg.num_cameras() * cfg.attention.keypoints_per_camera;
  ASSERT_EQ(To, 2);
  int64_t all_over = 0, all_over_slot = 0, routes = 0, n = 0, frames_differ_slot = 0;
  for (int s = 0; s < 200; ++s) {
    StepNoise a, slot;
    draw_step_noise(per_keypoint, 5, s, B, a);
    draw_step_noise(cfg, 5, s, B, slot);
    EXPECT_EQ(a.noise, slot.noise);
    EXPECT_EQ(a.timesteps, slot.timesteps);
    ASSERT_EQ(a.route_override.size(), static_cast<size_t>(B) * To * CK);
    for (int b = 0; b < B; ++b) {
      bool every = true, every_slot = true;
      for (int i = 0; i < CK; ++i) {
        const size_t f0 = static_cast<size_t>(b) * To * CK + i, f1 = f0 + CK;
        EXPECT_EQ(a.route_override[f0], a.route_override[f1]);
        frames_differ_slot += slot.route_override[f0] != slot.route_override[f1];
        routes += a.route_override[f0], ++n;
        every = every && a.route_override[f0] && a.route_override[f1];
        every_slot = every_slot && slot.route_override[f0] && slot.route_override[f1];
      }
      all_over += every, all_over_slot += every_slot;
    }
  }
  const double samples = 200.0 * B;
  EXPECT_NEAR(routes / double(n), 0.5, 0.02);
  EXPECT_NEAR(all_over / samples, 0.25, 0.02);        // p^(C K)
  EXPECT_NEAR(all_over_slot / samples, 0.0625, 0.01);  // p^(To C K)
  EXPECT_GT(frames_differ_slot, 0);
}

// loss.keypoint_noise_px: its own stream (the other draws are those without it, so every earlier
// run is unchanged), N(0, 1) per label coordinate, applied in pixels to the valid labels only.
TEST(StepNoise, KeypointNoiseHasItsOwnStreamAndMovesValidLabelsInPixels) {
  PolicyConfig cfg = tiny_config();  // 16 x 16 image, To = 2, C = 1, K = 2
  PolicyConfig noisy = cfg;
  noisy.loss.keypoint_noise_px = 3;
  const int B = 64;
  StepNoise clean, a;
  draw_step_noise(cfg, 9, 4, B, clean);
  draw_step_noise(noisy, 9, 4, B, a);
  EXPECT_TRUE(clean.keypoint_noise.empty());
  EXPECT_EQ(a.timesteps, clean.timesteps);
  EXPECT_EQ(a.noise, clean.noise);
  EXPECT_EQ(a.route_override, clean.route_override);
  EXPECT_EQ(a.dropout_seed, clean.dropout_seed);
  ASSERT_EQ(a.keypoint_noise.size(), static_cast<size_t>(B) * 2 * 1 * 2 * 2);
  double sum = 0, sq = 0;
  int64_t n = 0;
  for (int s = 0; s < 100; ++s) {
    StepNoise d;
    draw_step_noise(noisy, 9, s, B, d);
    for (float e : d.keypoint_noise) sum += e, sq += e * e, ++n;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);  // n = 51200: SE 0.0044
  EXPECT_NEAR(sq / n, 1.0, 0.03);   // SE 0.0063

  Batch b;
  b.B = B;
  b.keypoints.assign(a.keypoint_noise.size(), 0.25f);
  b.kp_valid.assign(a.keypoint_noise.size() / 2, 1.0f);
  b.kp_valid[1] = 0;  // a lost label stays as it is (training ignores it)
  const Batch before = b;
  apply_keypoint_noise(cfg, clean, b);  // no noise drawn: nothing changes
  EXPECT_EQ(b.keypoints, before.keypoints);
  apply_keypoint_noise(noisy, a, b);
  const float unit = 3.0f * 2.0f / 15.0f;  // 3 px in the [-1, 1] units of a 16-pixel axis
  EXPECT_FLOAT_EQ(b.keypoints[0], 0.25f + unit * a.keypoint_noise[0]);
  EXPECT_FLOAT_EQ(b.keypoints[1], 0.25f + unit * a.keypoint_noise[1]);
  EXPECT_EQ(b.keypoints[2], 0.25f);
  EXPECT_EQ(b.keypoints[3], 0.25f);
  EXPECT_FLOAT_EQ(b.keypoints[4], 0.25f + unit * a.keypoint_noise[4]);
}

TEST(TrainerLog, CsvAndHistoryRoundTrip) {
  LogRow a;
  a.step = 3, a.lr = 1e-4, a.total = 0.5, a.diff = 0.25, a.kp = 0.125, a.feat = 0.125, a.grad_norm = 2, a.wall_s = 1.5;
  LogRow b = a;
  b.step = 4, b.val_total = 0.75, b.val_diff = 0.5, b.val_kp = 0.2, b.val_feat = 0.05, b.kl = 0.375, b.val_kl = 0.0625;
  EXPECT_EQ(csv_header(), "step,lr,total,diff,kp,feat,kl,grad_norm,val_total,val_diff,val_kp,val_feat,val_kl,wall_s\n");
  EXPECT_EQ(csv_line(a), "3,0.0001,0.5,0.25,0.125,0.125,0,2,,,,,,1.5\n");
  EXPECT_EQ(csv_line(b), "4,0.0001,0.5,0.25,0.125,0.125,0.375,2,0.75,0.5,0.2,0.05,0.0625,1.5\n");
  EXPECT_FALSE(a.has_val());
  EXPECT_TRUE(b.has_val());
  auto back = history_from_json(nlohmann::json::parse(history_to_json({a, b}).dump()));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(csv_line(back[0]), csv_line(a));
  EXPECT_EQ(csv_line(back[1]), csv_line(b));
  EXPECT_THROW(history_from_json(nlohmann::json{{"step", {1, 2}}}), Error);
  // A checkpoint from before act has no KL columns: its rows read back with KL 0, no validation KL.
  nlohmann::json old = history_to_json({a, b});
  old.erase("kl");
  old.erase("val_kl");
  auto before_act = history_from_json(old);
  ASSERT_EQ(before_act.size(), 2u);
  EXPECT_EQ(before_act[1].kl, 0.0);
  EXPECT_TRUE(std::isnan(before_act[1].val_kl));
  EXPECT_EQ(before_act[1].val_total, 0.75);
}

TEST(ValidationSplit, EveryKthOrLastN) {
  ValidationSplit s;
  EXPECT_EQ(s.held_out(25), (std::vector<int>{9, 19}));
  s.every = 0;
  EXPECT_TRUE(s.held_out(25).empty());
  s.last = 3;
  EXPECT_EQ(s.held_out(25), (std::vector<int>{22, 23, 24}));
}

TEST(Trainer, DeterministicAndResumeIsExact) {
  Fixture f;
  const std::string da = temp_dir("a"), db = temp_dir("b");
  // Uninterrupted run.
  LinearTestModel ma(f.cfg, 1);
  Trainer ta(ma, f.train, &f.val, f.facts, f.options(da, 12));
  ta.run();
  ASSERT_EQ(ta.history().size(), 12u);
  EXPECT_TRUE(fs::exists(da + "/final.ckpt"));
  EXPECT_TRUE(fs::exists(da + "/loss.png"));
  EXPECT_TRUE(ta.history()[3].has_val());  // validation at checkpoints
  EXPECT_FALSE(ta.history()[2].has_val());
  // The loss decreases on this convex problem (the trainer really optimises).
  EXPECT_LT(ta.history().back().total, ta.history().front().total);

  // Same seed, fresh objects: identical losses.
  {
    LinearTestModel m2(f.cfg, 1);
    TrainerOptions o = f.options("", 12);
    Trainer t2(m2, f.train, &f.val, f.facts, o);
    t2.run();
    for (size_t i = 0; i < 12; ++i) EXPECT_EQ(csv_line(t2.history()[i]).substr(0, 40), csv_line(ta.history()[i]).substr(0, 40));
  }

  // Interrupted at step 6 (last checkpoint at 4; log.csv already has rows 5 and 6).
  {
    LinearTestModel mb(f.cfg, 1);
    TrainerOptions o = f.options(db, 12);
    o.stop_at = 6;
    Trainer tb(mb, f.train, &f.val, f.facts, o);
    tb.run();
    EXPECT_EQ(log_without_wall(db + "/log.csv").size(), 7u);
    EXPECT_FALSE(fs::exists(db + "/final.ckpt"));
  }
  // Resume into a fresh model (other init seed: everything must come from the checkpoint).
  LinearTestModel mc(f.cfg, 99);
  Trainer tc(mc, f.train, &f.val, f.facts, f.options(db, 12));
  tc.resume(load_checkpoint(db + "/last.ckpt"), db + "/last.ckpt");
  EXPECT_EQ(tc.steps_done(), 4);
  EXPECT_EQ(log_without_wall(db + "/log.csv").size(), 5u);  // truncated back to the checkpoint
  tc.run();
  EXPECT_EQ(log_without_wall(db + "/log.csv"), log_without_wall(da + "/log.csv"));
  for (size_t i = 0; i < ma.params().size(); ++i)
    EXPECT_EQ(ma.params()[i].p->value.data, mc.params()[i].p->value.data) << ma.params()[i].name;
  // EMA, AdamW moments and step counters too.
  Checkpoint ca = load_checkpoint(da + "/final.ckpt"), cc = load_checkpoint(db + "/final.ckpt");
  ASSERT_EQ(ca.tensors.size(), cc.tensors.size());
  for (size_t i = 0; i < ca.tensors.size(); ++i) EXPECT_EQ(ca.tensors[i].data, cc.tensors[i].data) << ca.tensors[i].name;
  EXPECT_EQ(ca.meta.at("adam_t"), cc.meta.at("adam_t"));
  EXPECT_EQ(ca.meta.at("ema_step"), cc.meta.at("ema_step"));
  fs::remove_all(da);
  fs::remove_all(db);
}

TEST(Trainer, RefusesForeignCheckpoint) {
  Fixture f;
  const std::string d = temp_dir("foreign");
  LinearTestModel m(f.cfg, 1);
  Trainer t(m, f.train, nullptr, f.facts, f.options(d, 4));
  t.run();
  const Checkpoint ck = load_checkpoint(d + "/last.ckpt");
  auto expect_refused = [&](const PolicyConfig& cfg, uint64_t hash, uint64_t seed, const std::string& what) {
    try {
      check_checkpoint_matches(ck.meta, cfg, Variant::kDp, hash, seed);
      ADD_FAILURE() << "accepted a checkpoint with another " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  PolicyConfig other = f.cfg;
  other.train.lr = 3e-4;
  expect_refused(other, f.facts.data_hash, 11, "config");
  expect_refused(f.cfg, f.facts.data_hash + 1, 11, "data");
  expect_refused(f.cfg, f.facts.data_hash, 12, "seed");
  EXPECT_THROW(check_checkpoint_matches(ck.meta, f.cfg, Variant::kDefault, f.facts.data_hash, 11), Error);
  // Threads and the checkpoint interval may change on resume.
  PolicyConfig same = f.cfg;
  same.train.threads = 1;
  same.train.checkpoint_every = 7;
  EXPECT_NO_THROW(check_checkpoint_matches(ck.meta, same, Variant::kDp, f.facts.data_hash, 11));
  fs::remove_all(d);
}

TEST(Trainer, NanInBatchStopsWithoutTouchingCheckpoints) {
  Fixture f;
  const std::string d = temp_dir("nan");
  // A good checkpoint exists first.
  {
    LinearTestModel m(f.cfg, 1);
    Trainer t(m, f.train, nullptr, f.facts, f.options(d, 4));
    t.run();
  }
  const std::vector<uint8_t> before = read_file_bytes(d + "/last.ckpt");
  // The same run directory, data with a NaN in every window (odd frames: the normaliser's
  // limits stay finite), a checkpoint due every step.
  std::vector<data::Episode> bad = f.eps;
  for (auto& ep : bad)
    for (int t = 1; t < ep.num_steps(); t += 2) ep.joint_pos(t, 0) = ep.actions(t, 3) = std::nan("");
  TrainingData td(bad, f.cfg, false);
  LinearTestModel m(f.cfg, 1);
  TrainerOptions o = f.options(d, 40);
  o.checkpoint_every = 1;
  Trainer t(m, td, nullptr, f.facts, o);
  try {
    t.run();
    FAIL() << "trained on NaN";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file_bytes(d + "/last.ckpt"), before);
  fs::remove_all(d);
}

TEST(Plot, LineAndBarChartsRender) {
  plot::LineChart c;
  c.title = "t";
  c.log_y = true;
  c.series.push_back({"a", {1, 2, 3}, {1.0, 0.1, 0.01}});
  c.series.push_back({"b", {1, 2, 3}, {NAN, -1.0, 0.5}});  // skipped points
  auto png = plot::render_png(c);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  plot::LineChart empty;
  empty.series.push_back({"x", {1}, {NAN}});
  EXPECT_THROW(plot::render_png(empty), Error);
  plot::BarChart b;
  b.categories = {"dp", "dp-ga"};
  b.series_labels = {"ID", "OOD"};
  b.values = {{0.5, 0.9}, {0.1, 0.7}};
  EXPECT_GT(plot::render_png(b).size(), 8u);
  b.values[1].pop_back();
  EXPECT_THROW(plot::render_png(b), Error);
  EXPECT_EQ(plot::moving_average({1, 3, 5, 7}, 2), (std::vector<double>{1, 2, 4, 6}));
}
