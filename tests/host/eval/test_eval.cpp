// Closed-loop evaluation: oracle correction = projected truth (+ seeded noise), the target tracker
// carries dynamic overrides and leaves static ones, CSV/table round trip, and `dpga eval` through
// the real binary: byte-for-byte reproducibility (thread count included) and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../policy/test_trainer_fixture.h"
#include "eval/eval_policy.h"
#include "eval/report.h"
#include "eval/rollout.h"
#include "quant/model_blob.h"
#include "sim/env.h"
#include "util/error.h"

using namespace dpga;
namespace fs = std::filesystem;

namespace {

struct Cli {
  int status = 0;
  std::string out, err;
};

class EvalCli : public ::testing::Test {
 protected:
  static std::string bin_, dir_, ckpt_, cable_ckpt_;

  static Cli run(const std::string& args, const std::string& env_prefix = "") {
    static int n = 0;
    const std::string o = dir_ + "/out" + std::to_string(n) + ".txt", e = dir_ + "/err" + std::to_string(n++) + ".txt";
    Cli r;
    r.status = std::system((env_prefix + bin_ + " " + args + " > " + o + " 2> " + e).c_str());
    r.out = test::read_text(o);
    r.err = test::read_text(e);
    return r;
  }

  static void SetUpTestSuite() {
    const char* b = std::getenv("DPGA_BIN");
    ASSERT_NE(b, nullptr) << "DPGA_BIN is not set (ctest sets it)";
    bin_ = b;
    dir_ = test::temp_dir("eval");
    {
      std::ofstream f(dir_ + "/tiny.json");
      f << test::tiny_config_json().dump(2);
    }
    test::write_tiny_dataset(dir_ + "/ring.h5", 2, true);
    {
      data::DatasetWriter w(dir_ + "/cable.h5");
      for (int e = 0; e < 2; ++e) {
        data::Episode ep = test::tiny_episode(24, e, true);
        ep.task = "cable";
        w.append(ep);
      }
      w.commit();
    }
    for (const std::string t : {"ring", "cable"}) {
      Cli c = run("train --config " + dir_ + "/tiny.json --data " + dir_ + "/" + t + ".h5 --out " + dir_ + "/run_" + t +
                  " --steps 2 --quiet --threads 1");
      ASSERT_EQ(c.status, 0) << c.err;
    }
    ckpt_ = dir_ + "/run_ring/final.ckpt";
    cable_ckpt_ = dir_ + "/run_cable/final.ckpt";
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static void expect_one_error_line(const Cli& c, const std::string& needle) {
    EXPECT_NE(c.status, 0);
    EXPECT_NE(c.err.find("dpga eval: error:"), std::string::npos) << c.err;
    EXPECT_NE(c.err.find(needle), std::string::npos) << c.err;
    EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
  }
};
std::string EvalCli::bin_, EvalCli::dir_, EvalCli::ckpt_, EvalCli::cable_ckpt_;

std::string without_wall_column(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

}  // namespace

TEST_F(EvalCli, SameCommandSameTableAndCsvAnyThreadCount) {
  const std::string common = "eval --policy " + ckpt_ +
                             " --task ring --conditions id,pos-app-ood --rollouts 1 --seed 5 --correct oracle "
                             "--click-noise 1.5 --quiet ";
  Cli a = run(common + "--threads 1 --out " + dir_ + "/rep_a");
  ASSERT_EQ(a.status, 0) << a.err;
  Cli b = run(common + "--threads 1 --out " + dir_ + "/rep_b");
  ASSERT_EQ(b.status, 0) << b.err;
  Cli c = run(common + "--threads 2 --out " + dir_ + "/rep_c");
  ASSERT_EQ(c.status, 0) << c.err;
  const std::string ta = test::read_text(dir_ + "/rep_a/table.md");
  ASSERT_FALSE(ta.empty());
  EXPECT_NE(ta.find("| DP-GA | default | float | oracle | 1 |"), std::string::npos) << ta;
  EXPECT_EQ(ta, test::read_text(dir_ + "/rep_b/table.md"));
  EXPECT_EQ(ta, test::read_text(dir_ + "/rep_c/table.md"));
  const std::string ca = without_wall_column(test::read_text(dir_ + "/rep_a/rollouts.csv"));
  EXPECT_EQ(std::count(ca.begin(), ca.end(), '\n'), 3);
  EXPECT_EQ(ca, without_wall_column(test::read_text(dir_ + "/rep_b/rollouts.csv")));
  EXPECT_EQ(ca, without_wall_column(test::read_text(dir_ + "/rep_c/rollouts.csv")));
  EXPECT_TRUE(fs::exists(dir_ + "/rep_a/success.png"));
  const std::string da = test::read_text(dir_ + "/rep_a/diagnostics.md");
  EXPECT_NE(da.find("| DP-GA | default | float | oracle | id | 1 |"), std::string::npos) << da;
  EXPECT_EQ(da, test::read_text(dir_ + "/rep_c/diagnostics.md"));
  // --report rebuilds the same table and diagnostics from the CSV.
  Cli r = run("eval --report " + dir_ + "/rep_a/rollouts.csv --out " + dir_ + "/rep_r");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(ta, test::read_text(dir_ + "/rep_r/table.md"));
  EXPECT_EQ(da, test::read_text(dir_ + "/rep_r/diagnostics.md"));
}

TEST_F(EvalCli, BadInputIsOneErrorLine) {
  const std::string base = "eval --policy " + ckpt_ + " --task ring --conditions id --rollouts 1 --quiet ";
  expect_one_error_line(run("eval --policy " + cable_ckpt_ + " --task ring --rollouts 1 --quiet"),
                        "is a model for task 'cable'");
  expect_one_error_line(run(base + "--cameras front,left"), "camera");
  expect_one_error_line(run(base + "--correct oracle --override ring_top"), "no keypoint 'ring_top'");
  expect_one_error_line(run(base + "--click ring_low=40,5"), "outside the 32x32 image");
  expect_one_error_line(run(base + "--click 0=-1,5"), "outside");
  expect_one_error_line(run(base + "--correct interactive", "env -u DISPLAY "), "needs a display");
  expect_one_error_line(run(base + "--correct sometimes"), "unknown correction");
  expect_one_error_line(run("eval --policy " + dir_ + "/missing.ckpt --task ring"), "not found");
  expect_one_error_line(run(base + "--sampler euler"), "--sampler must be ddim or ddpm");
  expect_one_error_line(run(base + "--sampler ddpm --ddim-steps 4"), "--ddim-steps needs --sampler ddim");
  expect_one_error_line(run(base + "--correct oracle --track perfect"), "--track must be tracker or truth");
  expect_one_error_line(run(base + "--track truth"), "--track truth needs --correct oracle");
  expect_one_error_line(run(base + "--correct oracle --click-noise 2 --track truth"), "without --click / --click-noise");
  expect_one_error_line(run(base + "--track-noise 2"), "--track-noise needs a correction");
  expect_one_error_line(run(base + "--sampler-noise philox"), "--sampler-noise must be host or target");
  expect_one_error_line(run(base + "--correct oracle --track-loss drop"), "--track-loss must be hold or release");
  expect_one_error_line(run(base + "--correct oracle --track-min-ncc 1.5"), "--track-min-ncc must be in [0, 1]");
  expect_one_error_line(run(base + "--correct oracle --track-min-ncc 0.5 --track-template 4"),
                        "--track-template must be odd, 3..15");
  expect_one_error_line(run(base + "--correct oracle --track truth --track-loss release"),
                        "--track truth has no lost tracks");
  expect_one_error_line(run("eval --paired " + dir_ + "/a.csv"), "expected A.csv:B.csv");
  expect_one_error_line(run("eval --paired " + dir_ + "/a.csv:" + dir_ + "/b.csv"), "cannot read");
  expect_one_error_line(run("eval --paired " + dir_ + "/a.csv:" + dir_ + "/a.csv"), "given more than once");
  expect_one_error_line(run("eval --paired " + dir_ + "/a.csv:" + dir_ + "/b.csv " + dir_ + "/c.csv:" + dir_ +
                            "/./b.csv"),
                        "b.csv is given more than once");
}

// Oracle correction: the selected keypoints at their projected truth; click noise is seeded.
TEST(Correction, OracleIsProjectedTruthPlusSeededNoise) {
  eval::PolicyInfo info;
  info.cameras = {"front"};
  info.width = 128;
  info.height = 96;
  info.keypoints = 2;
  sim::EnvOptions eo;
  sim::Env env("ring", sim::Condition::PosOod, 3, 11, eo);
  env.reset();
  std::vector<double> truth;
  for (const auto& p : env.keypoints_world()) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(env.cameras()[0].project(p, uv));
    truth.push_back(uv.x());
    truth.push_back(uv.y());
  }
  eval::RolloutOptions o;
  o.correction = eval::Correction::kOracle;
  o.selection = eval::parse_override("pole_base", {"ring_low", "pole_base"}, {1, 0}, info.cameras);
  ASSERT_EQ(env.keypoints()[1].name, "pole_base");
  eval::Overrides exact = eval::first_frame_overrides(info, {truth}, {1, 0}, o, 7);
  EXPECT_EQ(exact.mask, (std::vector<uint8_t>{0, 1}));
  EXPECT_DOUBLE_EQ(exact.px[2], truth[2]);
  EXPECT_DOUBLE_EQ(exact.px[3], truth[3]);
  o.click_noise_px = 2.0;
  o.selection = eval::parse_override("all", {"ring_low", "pole_base"}, {1, 0}, info.cameras);
  eval::Overrides n1 = eval::first_frame_overrides(info, {truth}, {1, 0}, o, 7);
  eval::Overrides n2 = eval::first_frame_overrides(info, {truth}, {1, 0}, o, 7);
  eval::Overrides n3 = eval::first_frame_overrides(info, {truth}, {1, 0}, o, 8);
  EXPECT_EQ(n1.px, n2.px);
  EXPECT_NE(n1.px, n3.px);
  double d = 0;
  for (int i = 0; i < 4; ++i) d += std::fabs(n1.px[i] - truth[i]);
  EXPECT_GT(d, 0.0);
  EXPECT_LT(d, 4 * 4 * 2.0);  // within 4 sigma per coordinate
}

// The tracker moves an overridden dynamic keypoint with the image and leaves a static one.
TEST_F(EvalCli, TrackerCarriesDynamicOverridesStaticStay) {
  auto pol = eval::load_policy(ckpt_);
  const int W = pol->info().width, H = pol->info().height;
  auto frame_at = [&](int shift) {
    std::vector<uint8_t> img(static_cast<size_t>(W) * H * 3);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double xs = x - shift;
        const uint8_t v = static_cast<uint8_t>(128 + 100 * std::exp(-((xs - 12) * (xs - 12) + (y - 14) * (y - 14)) / 8.0) +
                                               20 * std::sin(0.7 * xs) * std::cos(0.5 * y));
        for (int c = 0; c < 3; ++c) img[(static_cast<size_t>(y) * W + x) * 3 + c] = v;
      }
    return img;
  };
  eval::Overrides o;
  o.px = {12, 14, 24, 6};
  o.mask = {1, 1};
  o.dynamic = {1, 0};
  pol->reset(o);
  std::vector<double> state(7, 0.5);
  auto f0 = frame_at(0), f1 = frame_at(2), f2 = frame_at(4);
  eval::StepResult r0 = pol->act({{f0.data()}, state}, 1);
  EXPECT_DOUBLE_EQ(r0.override_px[0], 12.0);
  pol->track({{f1.data()}, state});
  eval::StepResult r2 = pol->act({{f2.data()}, state}, 2);
  EXPECT_NEAR(r2.override_px[0], 16.0, 0.5);
  EXPECT_NEAR(r2.override_px[1], 14.0, 0.5);
  EXPECT_DOUBLE_EQ(r2.override_px[2], 24.0);
  EXPECT_DOUBLE_EQ(r2.override_px[3], 6.0);
  EXPECT_EQ(pol->lost_track_frames(), 0);
}

// The truth-tracking study (`--track truth`): a frame's truth replaces the LK tracker for the
// overridden dynamic keypoints; static ones stay where they were set.
TEST_F(EvalCli, TruthTrackingStudyReplacesTheTrackerForDynamicOverrides) {
  auto pol = eval::load_policy(ckpt_);
  const int W = pol->info().width, H = pol->info().height;
  std::vector<uint8_t> img(static_cast<size_t>(W) * H * 3, 90);
  eval::Overrides o;
  o.px = {12, 14, 24, 6};
  o.mask = {1, 1};
  o.dynamic = {1, 0};
  pol->reset(o);
  const std::vector<double> state(7, 0.5);
  eval::Frame f{{img.data()}, state, {12, 14, 24, 6}};
  pol->act(f, 1);
  f.truth_px = {20.5, 3.25, 1, 2};
  pol->track(f);
  f.truth_px = {21.5, 4.25, 1, 2};
  eval::StepResult r = pol->act(f, 2);
  EXPECT_DOUBLE_EQ(r.override_px[0], 21.5);
  EXPECT_DOUBLE_EQ(r.override_px[1], 4.25);
  EXPECT_DOUBLE_EQ(r.override_px[2], 24.0);  // static: stays where it was clicked
  EXPECT_DOUBLE_EQ(r.override_px[3], 6.0);

  // In a closed-loop rollout the overrides then sit on the projected truth at every policy call
  // (the static pole base does not move), unlike the LK tracker's.
  eval::RolloutSpec spec;
  spec.task = "ring";
  spec.world_idx = 2;
  eval::RolloutOptions ro;
  ro.correction = eval::Correction::kOracle;
  ro.selection = eval::parse_override("all", {"ring_low", "pole_base"}, {1, 0}, pol->info().cameras);
  ro.track_truth = true;
  const eval::RolloutResult truth = eval::run_rollout(*pol, spec, ro);
  ro.track_truth = false;
  const eval::RolloutResult tracked = eval::run_rollout(*pol, spec, ro);
  EXPECT_LT(truth.track_err_px, 1e-9);
  EXPECT_GT(tracked.track_err_px, 1e-3);
  EXPECT_EQ(truth.correction, "oracle+truth");  // never pooled with the tracked rows in a report
  EXPECT_EQ(tracked.correction, "oracle");
  // A subset of the keypoints is its own row too.
  ro.override_spec = "ring_low,pole_base";
  ro.selection = eval::parse_override(ro.override_spec, {"ring_low", "pole_base"}, {1, 0}, pol->info().cameras);
  EXPECT_EQ(eval::run_rollout(*pol, spec, ro).correction, "oracle[ring_low+pole_base]");
}

namespace {

// A policy whose chunk holds the current joints, except row 0 (the oldest observation frame's
// action, already executed) which is NaN: the env rejects non-finite actions, so a rollout that
// executed row 0 would throw.
class HoldStillPolicy : public eval::EvalPolicy {
 public:
  HoldStillPolicy() {
    info_.kind = "float";
    info_.variant = "dp";
    info_.task = "ring";
    info_.cameras = {"front"};
    info_.width = 128;
    info_.height = 96;
    info_.obs_horizon = 2;
    info_.action_horizon = 16;
    info_.action_execute = 8;
    info_.state_dim = info_.action_dim = 7;
  }
  const eval::PolicyInfo& info() const override { return info_; }
  void set_cameras(const std::vector<std::string>& cameras) { info_.cameras = cameras; }
  void set_keypoints(int k) { info_.keypoints = k; }
  void reset(const eval::Overrides&) override { calls = 0; }
  void track(const eval::Frame&) override {}
  void observe(const eval::Frame&) override {}
  eval::StepResult act(const eval::Frame& f, uint64_t) override {
    ++calls;
    eval::StepResult r;
    for (int s = 0; s < info_.action_horizon; ++s)
      for (int j = 0; j < 7; ++j) r.actions.push_back(s == 0 ? std::nan("") : f.state[j]);
    r.keypoints_px = keypoints_px;
    if (!keypoints_px.empty()) {  // the second keypoint of every camera overridden, at (0, 0)
      r.override_px = std::vector<double>(keypoints_px.size(), 0.0);
      for (size_t i = 0; i < keypoints_px.size() / 2; ++i) r.override_on.push_back(i % 2);
    }
    return r;
  }
  std::vector<double> keypoints_px;  // predicted keypoints to report (empty: none, as dp)
  std::vector<double> predict_keypoints(const eval::Frame&) override { return {}; }
  int lost_track_frames() const override { return 0; }
  void set_keypoint_noise(double, uint64_t) override {}
  void set_track_loss(const eval::TrackLoss&) override {}
  int calls = 0;

 private:
  eval::PolicyInfo info_;
};

}  // namespace

// Execution starts at chunk row obs_horizon - 1 (the current frame), as the chunk was trained.
TEST(Rollout, ExecutesFromTheCurrentFramesRow) {
  HoldStillPolicy p;
  eval::RolloutSpec spec;
  spec.task = "ring";
  eval::RolloutResult r;
  ASSERT_NO_THROW(r = eval::run_rollout(p, spec, {}));
  EXPECT_FALSE(r.success);
  EXPECT_GT(r.steps, 100);
  // 8 actions per chunk until the timeout.
  EXPECT_EQ(p.calls, (r.steps + 7) / 8);
  // Diagnostics: holding still never lifts the ring; no keypoints, no keypoint errors.
  EXPECT_FALSE(r.subgoal);
  EXPECT_TRUE(std::isnan(r.kp_err0_px));
  EXPECT_TRUE(std::isnan(r.kp_err_px));
  EXPECT_TRUE(std::isnan(r.track_err_px));
}

// --track truth hands every frame its own truth: the history frame (observed one step before the
// chunk's frame) carries neither the chunk frame's truth nor that of the last tracked frame before
// it. The resting ring creeps (KeypointErrorsAgainstTheProjectedTruth), so the three differ.
TEST(Rollout, TruthTrackingGivesEachFrameItsOwnTruth) {
  struct Recorder : HoldStillPolicy {
    void track(const eval::Frame& f) override { tracked = f.truth_px; }
    void observe(const eval::Frame& f) override { observed = f.truth_px; }
    eval::StepResult act(const eval::Frame& f, uint64_t seed) override {
      EXPECT_EQ(f.truth_px.size(), 4u);  // one camera x two keypoints x (u, v)
      if (!observed.empty()) {
        ++observes;
        same_as_act += observed == f.truth_px;
        same_as_track += observed == tracked;
      }
      observed.clear();
      return HoldStillPolicy::act(f, seed);
    }
    std::vector<double> tracked, observed;
    int observes = 0, same_as_act = 0, same_as_track = 0;
  } p;
  p.set_keypoints(2);
  eval::RolloutSpec spec;
  spec.task = "ring";
  eval::RolloutOptions o;
  o.correction = eval::Correction::kOracle;
  o.selection = eval::parse_override("all", {"ring_low", "pole_base"}, {1, 0}, {"front"});
  o.track_truth = true;
  eval::run_rollout(p, spec, o);
  ASSERT_GT(p.observes, 10);
  EXPECT_LT(p.same_as_act, p.observes / 2);
  EXPECT_LT(p.same_as_track, p.observes / 2);
}

// The keypoint errors are distances to the projected truth, per camera and keypoint in the
// [C][K][u, v] layout. Two cameras with different offsets per (camera, keypoint): 5, 5, 10 and
// 0 px, mean 5 (a swapped layout compares against the wrong truth and gives another mean).
// The override of the static pole base at (0, 0) in both cameras is off by the truth's
// distance from the image corner.
TEST(Rollout, KeypointErrorsAgainstTheProjectedTruth) {
  eval::RolloutSpec spec;
  spec.task = "ring";
  spec.world_idx = 4;
  sim::EnvOptions eo;
  eo.width = 128;
  eo.height = 96;
  eo.cameras = {"front", "left"};
  sim::Env env(spec.task, spec.condition, spec.world_idx, eval::env_seed(spec), eo);
  env.reset();
  auto project = [&](int c, const Eigen::Vector3d& w) {
    Eigen::Vector2d uv;
    EXPECT_TRUE(env.cameras()[c].project(w, uv));
    return uv;
  };
  std::vector<Eigen::Vector2d> truth;  // [c][k]
  for (int c = 0; c < 2; ++c)
    for (const Eigen::Vector3d& w : env.keypoints_world()) truth.push_back(project(c, w));
  const std::vector<Eigen::Vector2d> offset = {{3, 4}, {3, -4}, {6, 8}, {0, 0}};
  HoldStillPolicy p;
  p.set_cameras(eo.cameras);
  for (size_t i = 0; i < 4; ++i) {
    p.keypoints_px.push_back(truth[i].x() + offset[i].x());
    p.keypoints_px.push_back(truth[i].y() + offset[i].y());
  }
  const eval::RolloutResult r = eval::run_rollout(p, spec, {});
  EXPECT_NEAR(r.kp_err0_px, 5.0, 1e-9);
  EXPECT_NEAR(r.track_err_px, (truth[1].norm() + truth[3].norm()) / 2, 1e-6);  // the pole base is static
  // Over the rollout the static keypoint's errors stay and the resting ring's low point creeps:
  // by the triangle inequality the mean moves by at most the mean creep over the four entries.
  // The creep is measured on a copy of the world held still the same way (the current joints
  // every 8 steps).
  sim::Observation obs = env.reset();
  double creep[2] = {0, 0};
  sim::Action hold = obs.state;
  for (int t = 0; t < r.steps; ++t) {
    if (t % 8 == 0) hold = obs.state;
    obs = env.step(hold);
    for (int c = 0; c < 2; ++c)
      creep[c] = std::max(creep[c], (project(c, env.keypoints_world()[0]) - truth[2 * c]).norm());
  }
  EXPECT_GT(creep[0], 0.0);  // (about 2 px in the front image over the 15 s: the ring relaxes at rest)
  EXPECT_LE(std::abs(r.kp_err_px - 5.0), (creep[0] + creep[1]) / 4 + 1e-6);
  EXPECT_NE(r.kp_err_px, r.kp_err0_px);  // averaged over the calls, not the first one repeated
}

TEST(Report, TableMeanStdOverSeedsAndCsvRoundTrip) {
  std::vector<eval::CsvRow> rows;
  for (int seed = 0; seed < 2; ++seed)
    for (int r = 0; r < 4; ++r) {
      eval::CsvRow c;
      c.label = "DP-GA";
      c.model = "m" + std::to_string(seed);
      c.kind = "float";
      c.variant = "default";
      c.task = "ring";
      c.condition = "id";
      c.correction = "oracle";
      c.rollout = r;
      c.world_idx = r % 2;
      c.success = r < (seed == 0 ? 1 : 3);  // 25% and 75%
      c.diagnostics = true;
      c.subgoal = r < 2;
      c.kp_err0_px = r == 3 ? NAN : 1.0 + r;  // one rollout without a value
      c.kp_err_px = 2.0;
      rows.push_back(c);
    }
  auto back = eval::parse_csv(eval::format_csv(rows), "mem");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(eval::format_csv(back), eval::format_csv(rows));
  EXPECT_TRUE(back[1].subgoal);
  EXPECT_FALSE(back[2].subgoal);
  EXPECT_DOUBLE_EQ(back[2].kp_err0_px, 3.0);
  EXPECT_TRUE(std::isnan(back[3].kp_err0_px));
  EXPECT_TRUE(std::isnan(back[0].track_err_px));
  // subgoal 4 of 8, first-frame error mean of 1, 2, 3 per seed, no override values; world 0 has
  // rollouts 0 and 2 of each seed (1 + 2 successes), world 1 rollouts 1 and 3 (0 + 1).
  EXPECT_NE(eval::format_diagnostics(back).find("| DP-GA | default | float | oracle | id | 8 | 50.0 | 2.000 | 2.000 | - | 3/4 1/4 |"),
            std::string::npos)
      << eval::format_diagnostics(back);
  // The first CSV format (no diagnostic columns) still reads; it has no diagnostics to show.
  const std::string v1 =
      "label,model,kind,variant,training_seed,task,condition,world_idx,rollout,correction,success,steps,"
      "lost_track_frames,wall_s\nDP-GA,m0,float,default,0,ring,id,0,0,none,1,86,0,2.078\n";
  auto old = eval::parse_csv(v1, "v1");
  ASSERT_EQ(old.size(), 1u);
  EXPECT_TRUE(old[0].success);
  EXPECT_FALSE(old[0].diagnostics);
  EXPECT_DOUBLE_EQ(old[0].wall_s, 2.078);
  EXPECT_EQ(eval::format_diagnostics(old), "");
  // Written again (as --report does when it merges), such a row stays one without diagnostics.
  auto merged = eval::parse_csv(eval::format_csv(old), "merged");
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_FALSE(merged[0].diagnostics);
  EXPECT_EQ(eval::format_diagnostics(merged), "");
  auto t = eval::summarize(back);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_DOUBLE_EQ(t[0].mean[0], 50.0);
  EXPECT_NEAR(t[0].stddev[0], std::sqrt(2 * 25.0 * 25.0), 1e-9);
  EXPECT_TRUE(std::isnan(t[0].mean[1]));
  EXPECT_NE(eval::format_table(t, "ring").find("50.0 ± 35.4 (n=8)"), std::string::npos);
  // One training seed has no spread over seeds: no "± 0.0".
  auto one = eval::summarize(old);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_TRUE(std::isnan(one[0].stddev[0]));
  EXPECT_NE(eval::format_table(one, "ring").find("| 1 | 100.0 (n=1) | - |"), std::string::npos)
      << eval::format_table(one, "ring");
  EXPECT_THROW(eval::parse_csv("nope\n", "mem"), Error);
}

// Paired comparison: rows matched on (condition, world, rollout, correction) per file pair, pooled
// over pairs; the paired SE comes from the discordant pairs; unmatched rollouts are an error.
TEST(Report, PairedComparisonMatchesRolloutsAndPoolsFilePairs) {
  auto row = [](const std::string& kind, const std::string& cond, int rollout, bool ok) {
    eval::CsvRow c;
    c.label = "DP-GA";
    c.kind = kind;
    c.variant = "default";
    c.task = "ring";
    c.condition = cond;
    c.correction = "none";
    c.rollout = rollout;
    c.world_idx = rollout % 10;
    c.success = ok;
    return c;
  };
  // Seed file pair 1: id, 10 rollouts: A succeeds in 0-3, B in 0-4 (one B-only pair).
  // File pair 2: id, the same 10 keys: A in 0-1 and 9, B in 0-1 (one A-only); pos-ood listed first.
  std::vector<eval::RunPair> runs(2);
  for (int r = 0; r < 10; ++r) {
    runs[0].first.push_back(row("float", "id", r, r < 4));
    runs[0].second.push_back(row("target", "id", r, r < 5));
  }
  runs[1].first.push_back(row("float", "pos-ood", 0, true));
  runs[1].second.push_back(row("target", "pos-ood", 0, true));
  for (int r = 0; r < 10; ++r) {
    runs[1].first.push_back(row("float", "id", r, r < 2 || r == 9));
    runs[1].second.push_back(row("target", "id", r, r < 2));
  }
  const auto cells = eval::compare_paired(runs);
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0].condition, "id");  // the paper's order, not the files'
  EXPECT_EQ(cells[0].pairs, 20);
  EXPECT_EQ(cells[0].a_success, 7);
  EXPECT_EQ(cells[0].b_success, 7);
  EXPECT_EQ(cells[0].a_only, 1);
  EXPECT_EQ(cells[0].b_only, 1);
  EXPECT_EQ(cells[1].pairs, 1);
  // d = 0 with two discordant pairs of 20: SE = sqrt((2 / 19) / 20) = 7.3 points; unpaired
  // sqrt(2 * 0.35 * 0.65 / 20) = 15.1.
  const std::string md = eval::format_paired(cells, "float", "target");
  EXPECT_NE(md.find("| none | id | 20 | 35.0 | 35.0 | +0.0 ± 7.3 | 1 | 1 | 15.1 |"), std::string::npos) << md;
  // A rollout in one file only, or twice in one file, is not a pairing.
  std::vector<eval::RunPair> bad = {runs[0]};
  bad[0].second.back().rollout = 11;
  EXPECT_THROW(eval::compare_paired(bad), Error);
  bad = {runs[0]};
  bad[0].first.push_back(bad[0].first.front());
  bad[0].second.push_back(row("target", "id", 12, true));
  EXPECT_THROW(eval::compare_paired(bad), Error);
}

// The .dpga model through the target library in the loop: same command -> same table, and the
// row says "target"; a mutated blob is one error line.
TEST_F(EvalCli, TargetLibraryInTheLoopReproducible) {
  Cli q = run("quantize --ckpt " + ckpt_ + " --data " + dir_ + "/ring.h5 --out " + dir_ + "/m.dpga --calib 4 --heldout 2");
  ASSERT_EQ(q.status, 0) << q.err;
  const std::string cmd = "eval --policy " + dir_ + "/m.dpga --task ring --conditions app-ood --rollouts 1 --seed 2 "
                          "--correct oracle --quiet --threads 1 --out ";
  Cli a = run(cmd + dir_ + "/tq_a");
  ASSERT_EQ(a.status, 0) << a.err;
  Cli b = run(cmd + dir_ + "/tq_b");
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string ta = test::read_text(dir_ + "/tq_a/table.md");
  EXPECT_NE(ta.find("| DP-GA | default | target | oracle | 1 |"), std::string::npos) << ta;
  EXPECT_EQ(ta, test::read_text(dir_ + "/tq_b/table.md"));
  // A .dpga does not store its training seed: the CSV leaves the field empty rather than say 0.
  const auto rows = eval::read_csv(dir_ + "/tq_a/rollouts.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows[0].training_seed, -1);
  EXPECT_NE(test::read_text(dir_ + "/tq_a/rollouts.csv").find(",target,default,,ring,"), std::string::npos);
  EXPECT_EQ(without_wall_column(test::read_text(dir_ + "/tq_a/rollouts.csv")),
            without_wall_column(test::read_text(dir_ + "/tq_b/rollouts.csv")));
  // The cameras are the ones named in the blob: the same model renamed to "left" names the left
  // camera (the one the rollout then renders).
  EXPECT_EQ(eval::load_target_policy(dir_ + "/m.dpga")->info().cameras, std::vector<std::string>{"front"});
  quant::QuantizedModel renamed = quant::read_blob_file(dir_ + "/m.dpga");
  renamed.camera_names[0] = "left";
  quant::write_blob_file(dir_ + "/m_left.dpga", renamed);
  EXPECT_EQ(eval::load_target_policy(dir_ + "/m_left.dpga")->info().cameras, std::vector<std::string>{"left"});
  // The blob stores its task: evaluating it on another task is refused.
  expect_one_error_line(run("eval --policy " + dir_ + "/m.dpga --task cable --rollouts 1 --quiet"),
                        "is a model for task 'ring'");
  {
    std::ofstream f(dir_ + "/bad.dpga", std::ios::binary);
    f << "DPGAnot a model at all, just bytes";
  }
  expect_one_error_line(run("eval --policy " + dir_ + "/bad.dpga --task ring --rollouts 1 --quiet"), "bad.dpga");
  // The target tracks its own overrides: the truth-tracking study is for float checkpoints.
  expect_one_error_line(run("eval --policy " + dir_ + "/m.dpga --task ring --rollouts 1 --correct oracle --track truth --quiet"),
                        "--track truth is not supported for .dpga models");
}

// The dp family through the target library: a tiny dp and mop-point run quantized to .dpga
// (format version 3) and evaluated in the loop; dp takes no correction, mop-point's oracle
// correction is the prompt the target tracks and draws as markers. Reproducible like DP-GA.
TEST_F(EvalCli, DpAndMopPointThroughTheTargetLibrary) {
  for (const std::string v : {"dp", "mop-point"}) {
    const std::string run_dir = dir_ + "/run_" + v, blob = dir_ + "/" + v + ".dpga";
    Cli t = run("train --config " + dir_ + "/tiny.json --variant " + v + " --data " + dir_ + "/ring.h5 --out " + run_dir +
                " --steps 2 --quiet --threads 1");
    ASSERT_EQ(t.status, 0) << t.err;
    Cli q = run("quantize --ckpt " + run_dir + "/final.ckpt --data " + dir_ + "/ring.h5 --out " + blob +
                " --calib 4 --heldout 2");
    ASSERT_EQ(q.status, 0) << q.err;
    const std::string correct = v == "dp" ? "" : "--correct oracle ";
    const std::string cmd = "eval --policy " + blob + " --task ring --conditions app-ood --rollouts 1 --seed 2 " +
                            correct + "--quiet --threads 1 --out ";
    Cli a = run(cmd + dir_ + "/" + v + "_a");
    ASSERT_EQ(a.status, 0) << a.err;
    Cli b = run(cmd + dir_ + "/" + v + "_b");
    ASSERT_EQ(b.status, 0) << b.err;
    const std::string ta = test::read_text(dir_ + "/" + v + "_a/table.md");
    EXPECT_NE(ta.find("| " + v + " | target |"), std::string::npos) << ta;
    EXPECT_EQ(ta, test::read_text(dir_ + "/" + v + "_b/table.md"));
    EXPECT_EQ(without_wall_column(test::read_text(dir_ + "/" + v + "_a/rollouts.csv")),
              without_wall_column(test::read_text(dir_ + "/" + v + "_b/rollouts.csv")));
    if (v == "dp")
      expect_one_error_line(run("eval --policy " + blob + " --task ring --rollouts 1 --correct oracle --quiet"),
                            "takes no keypoints");
  }
}

// The ACT baseline: float only. Its checkpoint runs in the loop (reproducibly, labelled ACT);
// quantize, a correction and sampler options are each refused with one line.
TEST_F(EvalCli, ActRunsAsAFloatBaseline) {
  const std::string run_dir = dir_ + "/run_act";
  Cli t = run("train --config " + dir_ + "/tiny.json --variant act --data " + dir_ + "/ring.h5 --out " + run_dir +
              " --steps 2 --quiet --threads 1");
  ASSERT_EQ(t.status, 0) << t.err;
  const std::string ckpt = run_dir + "/final.ckpt";
  const std::string cmd = "eval --policy " + ckpt + " --task ring --conditions id --rollouts 1 --seed 2 --quiet --threads 1 --out ";
  Cli a = run(cmd + dir_ + "/act_a");
  ASSERT_EQ(a.status, 0) << a.err;
  Cli b = run(cmd + dir_ + "/act_b");
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string ta = test::read_text(dir_ + "/act_a/table.md");
  EXPECT_NE(ta.find("| ACT | act | float | none | 1 |"), std::string::npos) << ta;
  EXPECT_EQ(ta, test::read_text(dir_ + "/act_b/table.md"));
  EXPECT_EQ(without_wall_column(test::read_text(dir_ + "/act_a/rollouts.csv")),
            without_wall_column(test::read_text(dir_ + "/act_b/rollouts.csv")));
  Cli q = run("quantize --ckpt " + ckpt + " --data " + dir_ + "/ring.h5 --out " + dir_ + "/act.dpga");
  EXPECT_NE(q.status, 0);
  EXPECT_NE(q.err.find("dpga quantize: error: "), std::string::npos) << q.err;
  EXPECT_NE(q.err.find("float-only baseline"), std::string::npos) << q.err;
  EXPECT_EQ(std::count(q.err.begin(), q.err.end(), '\n'), 1) << q.err;
  EXPECT_FALSE(fs::exists(dir_ + "/act.dpga"));
  expect_one_error_line(run("eval --policy " + ckpt + " --task ring --rollouts 1 --correct oracle --quiet"),
                        "takes no keypoints");
  expect_one_error_line(run("eval --policy " + ckpt + " --task ring --rollouts 1 --sampler ddpm --quiet"),
                        "sampler options apply to the diffusion variants");
}

// --sampler-noise target: the float checkpoint draws the target library's noise for the same seed,
// so the shipped float model and its .dpga sample nearly the same chunk: what is left is the
// quantization error (measured: 0.031 RMS per raw action entry, against 0.112 with the trainer's
// own noise, whose draw is independent of the target's).
TEST(SamplerNoise, TargetStreamPairsTheFloatModelWithItsBlob) {
  const std::string root = std::getenv("DPGA_ROOT") ? std::getenv("DPGA_ROOT") : ".";
  eval::FloatSampling paired;
  paired.target_noise = true;
  auto fl_paired = eval::load_policy(root + "/models/m7_ring.ckpt", paired);
  auto fl_host = eval::load_policy(root + "/models/m7_ring.ckpt");
  auto tgt = eval::load_policy(root + "/models/m7_ring.dpga");
  EXPECT_THROW(eval::load_policy(root + "/models/m7_ring.dpga", paired), Error);  // the blob has one noise

  eval::RolloutSpec spec;
  spec.task = "ring";
  sim::EnvOptions eo;
  eo.width = fl_host->info().width;
  eo.height = fl_host->info().height;
  eo.cameras = fl_host->info().cameras;
  sim::Env env(spec.task, spec.condition, spec.world_idx, eval::env_seed(spec), eo);
  const sim::Observation obs = env.reset();
  eval::Frame f;
  for (const auto& img : obs.rgb) f.rgb.push_back(img.data());
  f.state.assign(obs.state.data(), obs.state.data() + obs.state.size());

  double paired_ss = 0, host_ss = 0;
  size_t n = 0;
  for (uint64_t seed : {1ull, 2ull, 3ull}) {
    for (auto* p : {fl_paired.get(), fl_host.get(), tgt.get()}) p->reset({});
    const eval::StepResult a = fl_paired->act(f, seed), b = fl_host->act(f, seed), t = tgt->act(f, seed);
    ASSERT_EQ(a.actions.size(), t.actions.size());
    for (size_t i = 0; i < t.actions.size(); ++i, ++n) {
      paired_ss += (a.actions[i] - t.actions[i]) * (a.actions[i] - t.actions[i]);
      host_ss += (b.actions[i] - t.actions[i]) * (b.actions[i] - t.actions[i]);
    }
  }
  const double paired_rms = std::sqrt(paired_ss / n), host_rms = std::sqrt(host_ss / n);
  std::printf("RMS difference to the target's chunk: paired %.4f, host noise %.4f\n", paired_rms, host_rms);
  EXPECT_LT(3 * paired_rms, host_rms);  // the pairing removes at least 2/3 of the difference
}

// The track-loss rule in both evaluation paths: the float path mirrors the target library's
// template check and release (docs/fixed-point.md 6.1), so on the same frames, from the same
// clicks, the shipped float model and its .dpga track, lose and release the same keypoints at
// the same frames and positions. Frames: 48 of a Ring rollout driven by the target's own chunks.
TEST(TrackLoss, FloatPathMirrorsTheTargetsRule) {
  const std::string root = std::getenv("DPGA_ROOT") ? std::getenv("DPGA_ROOT") : ".";
  auto fl = eval::load_policy(root + "/models/m7_ring.ckpt");
  auto tgt = eval::load_policy(root + "/models/m7_ring.dpga");
  const eval::PolicyInfo& info = tgt->info();
  sim::EnvOptions eo;
  eo.width = info.width;
  eo.height = info.height;
  eo.cameras = info.cameras;
  eval::RolloutSpec spec;
  spec.task = "ring";
  sim::Env env(spec.task, spec.condition, spec.world_idx, eval::env_seed(spec), eo);
  std::vector<sim::Observation> frames{env.reset()};
  auto frame_of = [](const sim::Observation& o) {
    eval::Frame f;
    for (const auto& img : o.rgb) f.rgb.push_back(img.data());
    f.state.assign(o.state.data(), o.state.data() + o.state.size());
    return f;
  };
  tgt->reset({});
  for (int chunk = 0; chunk < 6; ++chunk) {
    const eval::StepResult r = tgt->act(frame_of(frames.back()), 7 + chunk);
    for (int i = 0; i < 8; ++i) {
      sim::Action a;
      for (int j = 0; j < sim::kStateDim; ++j) a[j] = r.actions[static_cast<size_t>(1 + i) * info.action_dim + j];
      frames.push_back(env.step(a));
    }
  }
  // Clicks: the model's own first-frame keypoints, both of them (keypoint 0 is dynamic).
  const std::vector<double> pred = tgt->predict_keypoints(frame_of(frames[0]));
  eval::Overrides ov;
  ov.px = pred;
  ov.mask.assign(info.keypoints, 1);
  ov.dynamic = {1, 0};
  for (const bool release : {true, false}) {
    eval::TrackLoss rule;
    rule.release = release;
    rule.min_ncc = 0.95;
    std::vector<std::vector<double>> px[2];
    std::vector<std::vector<uint8_t>> on[2];
    int lost[2];
    for (int which = 0; which < 2; ++which) {
      eval::EvalPolicy& p = which == 0 ? *fl : *tgt;
      p.set_track_loss(rule);
      p.reset(ov);
      for (size_t t = 0; t < frames.size(); ++t) {
        if (t % 4 != 0) {
          p.track(frame_of(frames[t]));
          continue;
        }
        const eval::StepResult r = p.act(frame_of(frames[t]), 1);
        px[which].push_back(r.override_px);
        on[which].push_back(r.override_on);
      }
      lost[which] = p.lost_track_frames();
    }
    EXPECT_EQ(on[0], on[1]) << "release " << release;
    ASSERT_EQ(px[0].size(), px[1].size());
    for (size_t t = 0; t < px[0].size(); ++t)
      for (size_t i = 0; i < px[0][t].size(); ++i)
        EXPECT_NEAR(px[0][t][i], px[1][t][i], 1e-9) << "call " << t << ", release " << release;
    EXPECT_EQ(lost[0], lost[1]) << "release " << release;
    // The check fires on this sequence (the ring is grasped and lifted), and the static keypoint
    // is never tracked, lost or released.
    EXPECT_GT(lost[1], 0) << "release " << release;
    EXPECT_EQ(on[1].back()[0], release ? 0 : 1);
    EXPECT_EQ(on[1].back()[1], 1);
    if (release) EXPECT_EQ(lost[1], 1);
    std::printf("release %d: %d lost keypoint-frames over %zu frames\n", release, lost[1], frames.size());
  }
}
