// Env, conditions, expert and recording: determinism, keypoints in view, success checks that
// can fail, bad input.
#include <gtest/gtest.h>

#include "sim/env.h"
#include "sim/expert.h"
#include "sim/record.h"
#include "util/error.h"

using namespace dpga::sim;

TEST(Conditions, ParseAndRanges) {
  EXPECT_EQ(parse_condition("pos-app-ood"), Condition::PosAppOod);
  EXPECT_THROW(parse_condition("ood"), dpga::Error);
  EXPECT_THROW(task_spec("rope"), dpga::Error);
  EXPECT_THROW(target_position("ring", Condition::Id, 10), dpga::Error);
  EXPECT_THROW(target_position("ring", Condition::Demo, 2), dpga::Error);
}

TEST(Conditions, IdInterpolatesAndPosOodLeavesTheDemoSegment) {
  for (const std::string& task : task_names()) {
    const Eigen::Vector2d a = target_position(task, Condition::Demo, 0), b = target_position(task, Condition::Demo, 1);
    const Eigen::Vector2d axis = (b - a).normalized();
    for (int w = 0; w < 10; ++w) {
      const Eigen::Vector2d p = target_position(task, Condition::Id, w);
      const double s = (p - a).dot(axis) / (b - a).norm();
      EXPECT_GT(s, 0.0);
      EXPECT_LT(s, 1.0);
      EXPECT_NEAR(std::abs((p - a).x() * axis.y() - (p - a).y() * axis.x()), 0.0, 1e-12);
      EXPECT_EQ(target_position(task, Condition::AppOod, w), p);
      const Eigen::Vector2d q = target_position(task, Condition::PosOod, w);
      const double sq = (q - a).dot(axis) / (b - a).norm();
      const double off = std::abs((q - a).x() * axis.y() - (q - a).y() * axis.x());
      EXPECT_TRUE(sq < -0.1 || sq > 1.1 || off > 0.05) << task << " world " << w;
    }
  }
}

TEST(Tool, PitchLiftsTheFlangeXEnd) {
  EXPECT_GT(tool_rotation(0.0, 0.3).col(0).z(), 0.2);
  EXPECT_NEAR(tool_rotation(0.7, 0.0).col(2).z(), -1.0, 1e-12);
}

TEST(Env, KeypointsAreInViewAtTheStart) {
  EnvOptions opt;
  opt.render = false;
  opt.settle_s = 0.05;
  for (const std::string& task : task_names()) {
    for (Condition c : {Condition::Demo, Condition::Id, Condition::PosOod}) {
      for (int w = 0; w < num_worlds(c); w += 3) {
        Env env(task, c, w, 1, opt);
        env.reset();
        const Camera& cam = env.cameras()[0];
        for (const Eigen::Vector3d& p : env.keypoints_world()) {
          Eigen::Vector2d uv;
          ASSERT_TRUE(cam.project(p, uv));
          EXPECT_GT(uv.x(), 3);
          EXPECT_GT(uv.y(), 3);
          EXPECT_LT(uv.x(), cam.width - 4);
          EXPECT_LT(uv.y(), cam.height - 4);
        }
      }
    }
  }
}

TEST(Env, DoingNothingIsNotASuccess) {
  EnvOptions opt;
  opt.render = false;
  for (const std::string& task : task_names()) {
    Env env(task, Condition::Id, 3, 2, opt);
    Observation obs = env.reset();
    Action hold = obs.state;
    for (int k = 0; k < 10; ++k) obs = env.step(hold);
    EXPECT_FALSE(env.success()) << task;
    EXPECT_FALSE(env.task().subgoal()) << task;
    EXPECT_NEAR(env.time(), 1.0, 1e-9);
  }
}

// --target-jitter: the target moves by at most the jitter on x and y, deterministically per
// (seed, world), differently across seeds; without jitter it is the world's exact position, and
// the object placement draws do not change with it (their stream is separate).
TEST(Env, TargetJitterIsBoundedSeededAndOptional) {
  EnvOptions opt;
  opt.render = false;
  const Eigen::Vector2d nominal = target_position("ring", Condition::Demo, 1);
  EXPECT_EQ(Env("ring", Condition::Demo, 1, 5, opt).target_position(), nominal);
  opt.target_jitter_m = 0.02;
  std::vector<Eigen::Vector2d> seen;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    const Eigen::Vector2d t = Env("ring", Condition::Demo, 1, seed, opt).target_position();
    EXPECT_LE((t - nominal).cwiseAbs().maxCoeff(), 0.02);
    EXPECT_GT((t - nominal).norm(), 0.0);
    EXPECT_EQ(t, Env("ring", Condition::Demo, 1, seed, opt).target_position());
    for (const Eigen::Vector2d& s : seen) EXPECT_NE(t, s);
    seen.push_back(t);
  }
  Env jittered("ring", Condition::Demo, 1, 3, opt);
  opt.target_jitter_m = 0;
  Env exact("ring", Condition::Demo, 1, 3, opt);
  const Observation a = jittered.reset(), b = exact.reset();
  EXPECT_NE(a.keypoints_world[1], b.keypoints_world[1]);  // the pole moved
  EXPECT_EQ(a.keypoints_world[0], b.keypoints_world[0]);  // the ring did not
  opt.target_jitter_m = 0.2;
  EXPECT_THROW(Env("ring", Condition::Demo, 1, 3, opt), dpga::Error);
}

TEST(Env, RejectsNonFiniteActions) {
  EnvOptions opt;
  opt.render = false;
  Env env("ring", Condition::Id, 0, 0, opt);
  Observation obs = env.reset();
  Action a = obs.state;
  a[2] = std::nan("");
  EXPECT_THROW(env.step(a), dpga::Error);
}

TEST(Expert, SucceedsOnADemoEpisodeOfEachTask) {
  EnvOptions opt;
  opt.render = false;
  for (const std::string& task : task_names()) {
    Env env(task, Condition::Demo, 1, 3, opt);
    env.reset();
    Expert expert(env, 3);
    bool subgoal = false;  // the first stage (lifted / scooped) is passed on the way
    while (!expert.finished() && !env.done()) {
      env.step(expert.act(env));
      subgoal = subgoal || env.task().subgoal();
    }
    EXPECT_TRUE(subgoal) << task;
    EXPECT_TRUE(env.success()) << task;
    EXPECT_LT(env.time(), task_spec(task).timeout_s);
  }
}

// --grasp-jitter: the ring's grasp turns about the ring by a seeded offset within the bound, the
// episode's other draws (speed, timing, waypoint noise) stay, and the expert still succeeds.
TEST(Expert, GraspJitterTurnsTheRingGraspWithinItsBound) {
  EnvOptions opt;
  opt.render = false;
  auto grasp_of = [](const Expert& x) {
    for (const Waypoint& w : x.plan())
      if (w.label == "descend") return w;
    ADD_FAILURE() << "no descend waypoint";
    return Waypoint{};
  };
  int turned = 0;
  for (uint64_t seed = 3; seed < 5; ++seed) {
    Env env("ring", Condition::Demo, 1, seed, opt);
    env.reset();
    const Expert exact(env, seed);
    ExpertOptions xo;
    xo.grasp_jitter_deg = 40;
    Expert jittered(env, seed, xo);
    EXPECT_EQ(exact.style().grasp_offset_rad, 0.0);
    EXPECT_LE(std::abs(jittered.style().grasp_offset_rad), 40 * M_PI / 180);
    EXPECT_EQ(jittered.style().speed, exact.style().speed);
    ASSERT_EQ(jittered.plan().size(), exact.plan().size());
    for (size_t i = 0; i < exact.plan().size(); ++i)
      EXPECT_EQ(jittered.plan()[i].duration, exact.plan()[i].duration) << i;
    const Waypoint a = grasp_of(exact), b = grasp_of(jittered);
    // The grasp stays on the ring: its segment centres lie 6 cm from the centre, which starts
    // within 1 cm of (0.33, 0) (the ring settles before the plan).
    for (const Waypoint* w : {&a, &b})
      EXPECT_NEAR((w->pos.head<2>() - Eigen::Vector2d(0.33, 0)).norm(), 0.06, 0.016);
    if ((a.pos - b.pos).norm() > 0.01) ++turned;
    while (!jittered.finished() && !env.done()) env.step(jittered.act(env));
    EXPECT_TRUE(env.success()) << "seed " << seed << " offset " << jittered.style().grasp_offset_rad;
  }
  EXPECT_GE(turned, 1);
  // A recorded episode states its grasp turn only when it has one (old datasets stay as they were).
  EpisodeRequest req;
  req.task = "ring";
  req.seed = 4;
  req.env.width = 32;
  req.env.height = 24;
  EXPECT_TRUE(std::isnan(record_expert_episode(req).grasp_offset_deg));
  req.grasp_jitter_deg = 40;
  const double deg = record_expert_episode(req).grasp_offset_deg;
  EXPECT_LE(std::abs(deg), 40.0);
  EXPECT_NE(deg, 0.0);
  ExpertOptions bad;
  bad.grasp_jitter_deg = 90;
  Env env("ring", Condition::Demo, 1, 3, opt);
  env.reset();
  EXPECT_THROW(Expert(env, 3, bad), dpga::Error);
}

TEST(Record, SameRequestGivesIdenticalBytes) {
  EpisodeRequest req;
  req.task = "ring";
  req.condition = Condition::AppOod;
  req.world_idx = 4;
  req.seed = 11;
  req.env.width = 64;
  req.env.height = 48;
  const dpga::data::Episode a = record_expert_episode(req), b = record_expert_episode(req);
  ASSERT_GT(a.num_steps(), 20);
  EXPECT_EQ(a.num_steps(), b.num_steps());
  EXPECT_TRUE(a.rgb == b.rgb);
  EXPECT_EQ(a.rgb[0].size(), static_cast<size_t>(a.num_steps()) * 64 * 48 * 3);
  EXPECT_TRUE(a.joint_pos == b.joint_pos);
  EXPECT_TRUE(a.joint_vel == b.joint_vel);
  EXPECT_TRUE(a.actions == b.actions);
  EXPECT_TRUE(a.keypoints_world == b.keypoints_world);
  EXPECT_EQ(a.success, b.success);
  // A different seed changes the demonstration (human-like variation).
  req.seed = 12;
  const dpga::data::Episode c = record_expert_episode(req);
  EXPECT_FALSE(c.num_steps() == a.num_steps() && c.actions == a.actions);
}

TEST(Record, ParticlesAreDeterministicToo) {
  EnvOptions opt;
  opt.width = 32;
  opt.height = 24;
  std::vector<uint8_t> last[2];
  StateVector st[2];
  for (int run = 0; run < 2; ++run) {
    Env env("particle", Condition::PosAppOod, 7, 5, opt);
    Observation obs = env.reset();
    Expert expert(env, 5);
    for (int k = 0; k < 40; ++k) obs = env.step(expert.act(env));
    last[run] = obs.rgb[0];
    st[run] = obs.state;
  }
  EXPECT_TRUE(last[0] == last[1]);
  EXPECT_TRUE(st[0] == st[1]);
}

TEST(Record, DemoSplitIsHalfAndHalf) {
  int a = 0;
  for (int e = 0; e < 30; ++e) a += world_for_episode(Condition::Demo, e, 30) == 0;
  EXPECT_EQ(a, 15);
  EXPECT_EQ(world_for_episode(Condition::Id, 13, 30), 3);
}

// --successful-only: a failed slot is recorded again at the same world with seed + k * stride;
// after max_attempts failures the error names the world. The recorder here stands in for the
// expert so that failures happen on chosen seeds (the scripted expert rarely fails).
TEST(Record, SuccessfulEpisodeRetriesWithStridedSeedsAtTheSameWorld) {
  std::vector<uint64_t> seeds;
  std::vector<int> worlds;
  const EpisodeRecorder fails_below_70 = [&](const EpisodeRequest& r, double* s) {
    seeds.push_back(r.seed);
    worlds.push_back(r.world_idx);
    if (s) *s = 1.5;
    dpga::data::Episode ep;
    ep.seed = r.seed;
    ep.success = r.seed >= 70;
    return ep;
  };
  EpisodeRequest req;
  req.task = "cable";
  req.world_idx = 1;
  req.seed = 7;
  int attempts = 0;
  double sim_s = 0;
  const dpga::data::Episode ep = record_successful_episode(req, 10, 30, fails_below_70, &attempts, &sim_s);
  EXPECT_TRUE(ep.success);
  EXPECT_EQ(ep.seed, 97u);
  EXPECT_EQ(attempts, 4);
  EXPECT_DOUBLE_EQ(sim_s, 6.0);
  EXPECT_EQ(seeds, (std::vector<uint64_t>{7, 37, 67, 97}));
  EXPECT_EQ(worlds, (std::vector<int>{1, 1, 1, 1}));
  seeds.clear();
  try {
    record_successful_episode(req, 3, 30, fails_below_70, &attempts);
    ADD_FAILURE() << "three failures must throw";
  } catch (const dpga::Error& e) {
    EXPECT_NE(std::string(e.what()).find("failed 3 times at world 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(seeds.size(), 3u);
  EXPECT_EQ(attempts, 3);
}
