#pragma once
// One scripted-expert episode as a data::Episode (the contract with the dataset writer):
// frame t holds the observation at time t*0.1 s and the action the expert issued on it; the
// episode ends when the expert's plan is done or at the task's timeout.
#include <cstdint>
#include <functional>
#include <string>

#include "data/episode.h"
#include "sim/env.h"

namespace dpga::sim {

struct EpisodeRequest {
  std::string task;
  Condition condition = Condition::Demo;
  int world_idx = 0;
  uint64_t seed = 0;      // expert variation, object placement and table patches
  int episode_index = 0;
  EnvOptions env;
  double grasp_jitter_deg = 0;  // ExpertOptions::grasp_jitter_deg (ring)
};

// Runs the expert and returns the filled episode (keypoint truth projections are left to
// data::fill_projected_truth). `sim_seconds` (optional) receives the simulated time.
data::Episode record_expert_episode(const EpisodeRequest& req, double* sim_seconds = nullptr);

// A successful demonstration for one episode slot (`record --successful-only`): attempt a runs
// `record` on req with seed req.seed + a * seed_stride (a = 0, 1, ...; the same world, so the
// split stays balanced) until the episode succeeds; after max_attempts failures it throws
// dpga::Error naming the world and the seeds. `attempts` receives the number of runs.
using EpisodeRecorder = std::function<data::Episode(const EpisodeRequest&, double* sim_seconds)>;
data::Episode record_successful_episode(EpisodeRequest req, int max_attempts, uint64_t seed_stride,
                                        const EpisodeRecorder& record, int* attempts = nullptr,
                                        double* sim_seconds = nullptr);

// The demo split: episodes [0, n/2) at world 0 (position A), [n/2, n) at world 1 (position B);
// other conditions cycle through their 10 worlds.
int world_for_episode(Condition c, int episode, int num_episodes);

}  // namespace dpga::sim
