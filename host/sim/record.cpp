#include "sim/record.h"

#include <cmath>
#include <cstring>

#include "sim/expert.h"
#include "util/error.h"

namespace dpga::sim {

int world_for_episode(Condition c, int episode, int num_episodes) {
  if (c == Condition::Demo) return episode < (num_episodes + 1) / 2 ? 0 : 1;
  return episode % num_worlds(c);
}

data::Episode record_expert_episode(const EpisodeRequest& req, double* sim_seconds) {
  Env env(req.task, req.condition, req.world_idx, req.seed, req.env);
  Observation obs = env.reset();
  ExpertOptions xo;
  xo.grasp_jitter_deg = req.grasp_jitter_deg;
  Expert expert(env, req.seed, xo);
  data::Episode ep;
  if (req.grasp_jitter_deg > 0) ep.grasp_offset_deg = expert.style().grasp_offset_rad * 180.0 / M_PI;
  ep.task = req.task;
  ep.condition = condition_name(req.condition);
  ep.world_idx = req.world_idx;
  ep.target_x = env.target_position().x();
  ep.target_y = env.target_position().y();
  ep.seed = req.seed;
  ep.episode_index = req.episode_index;
  ep.control_dt = kControlDt;
  ep.cameras = env.cameras();
  for (const KeypointSpec& k : env.keypoints()) ep.keypoints.push_back({k.name, k.dynamic});
  const int K = static_cast<int>(ep.keypoints.size());
  const int C = static_cast<int>(ep.cameras.size());
  std::vector<StateVector> pos, vel;
  std::vector<Action> actions;
  std::vector<std::vector<Eigen::Vector3d>> kps;
  ep.rgb.assign(C, {});
  while (!expert.finished() && !env.done()) {
    const Action a = expert.act(env);
    ep.time.push_back(obs.time);
    pos.push_back(obs.state);
    vel.push_back(obs.velocity);
    kps.push_back(obs.keypoints_world);
    actions.push_back(a);
    for (int c = 0; c < C && !obs.rgb.empty(); ++c) ep.rgb[c].insert(ep.rgb[c].end(), obs.rgb[c].begin(), obs.rgb[c].end());
    obs = env.step(a);
  }
  const int T = static_cast<int>(ep.time.size());
  ep.joint_pos.resize(T, kStateDim);
  ep.joint_vel.resize(T, kStateDim);
  ep.actions.resize(T, kStateDim);
  ep.keypoints_world.resize(T, 3 * K);
  for (int t = 0; t < T; ++t) {
    ep.joint_pos.row(t) = pos[t].transpose();
    ep.joint_vel.row(t) = vel[t].transpose();
    ep.actions.row(t) = actions[t].transpose();
    for (int k = 0; k < K; ++k) ep.keypoints_world.block<1, 3>(t, 3 * k) = kps[t][k].transpose();
  }
  ep.success = env.success();
  if (sim_seconds) *sim_seconds = env.time();
  return ep;
}

data::Episode record_successful_episode(EpisodeRequest req, int max_attempts, uint64_t seed_stride,
                                        const EpisodeRecorder& record, int* attempts, double* sim_seconds) {
  require(max_attempts >= 1, "record_successful_episode: max_attempts must be >= 1");
  const uint64_t seed0 = req.seed;
  double total_s = 0;
  for (int a = 0; a < max_attempts; ++a) {
    req.seed = seed0 + static_cast<uint64_t>(a) * seed_stride;
    double s = 0;
    data::Episode ep = record(req, &s);
    total_s += s;
    if (attempts) *attempts = a + 1;
    if (sim_seconds) *sim_seconds = total_s;
    if (ep.success) return ep;
  }
  throw Error("the " + req.task + " expert failed " + std::to_string(max_attempts) + " times at world " +
              std::to_string(req.world_idx) + " (seeds " + std::to_string(seed0) + " + k * " +
              std::to_string(seed_stride) + ")");
}

}  // namespace dpga::sim
