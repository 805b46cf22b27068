// Closed-loop rollouts: the loop, first-frame overrides, seeds, the thread pool.
#include "eval/rollout.h"

#include <sys/select.h>
#include <sys/wait.h>
#include <unistd.h>

#include <omp.h>

#include <atomic>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <mutex>
#include <thread>

#include "eval/video_overlay.h"
#include "sim/env.h"
#include "util/error.h"

namespace dpga::eval {

namespace {

uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

uint64_t mix(uint64_t a, uint64_t b) { return splitmix(a ^ splitmix(b)); }

// Portable Gaussian (Box-Muller on splitmix draws): the same numbers with every libstdc++.
struct Gauss {
  uint64_t state;
  double uniform() {
    state = splitmix(state);
    return ((state >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double next() {
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

std::vector<std::vector<double>> truth_pixels(const sim::Env& env) {
  const std::vector<Eigen::Vector3d> kw = env.keypoints_world();
  std::vector<std::vector<double>> out;
  for (const sim::Camera& cam : env.cameras()) {
    std::vector<double> px;
    for (const Eigen::Vector3d& p : kw) {
      Eigen::Vector2d uv(-1, -1);
      cam.project(p, uv);
      px.push_back(uv.x());
      px.push_back(uv.y());
    }
    out.push_back(std::move(px));
  }
  return out;
}

}  // namespace

Correction parse_correction(const std::string& s) {
  if (s == "none") return Correction::kNone;
  if (s == "oracle") return Correction::kOracle;
  if (s == "interactive") return Correction::kInteractive;
  throw Error("unknown correction '" + s + "' (none, oracle, interactive)");
}

std::string correction_name(Correction c) {
  switch (c) {
    case Correction::kNone: return "none";
    case Correction::kOracle: return "oracle";
    case Correction::kInteractive: return "interactive";
  }
  return "?";
}

namespace {
// The CSV's correction column: truth-tracked rows must not pool with tracked ones in a report,
// nor a corrected subset of the keypoints with all of them ("oracle[pole_base]"; ',' -> '+'
// keeps the CSV's columns).
std::string correction_column(const RolloutOptions& o) {
  std::string col = correction_name(o.correction);
  if (o.correction != Correction::kNone && !o.override_spec.empty() && o.override_spec != "all") {
    std::string spec = o.override_spec;
    for (char& ch : spec)
      if (ch == ',') ch = '+';
    col += "[" + spec + "]";
  }
  col += o.track_truth ? "+truth" : "";
  // A different track-loss rule is a different correction (its own table row).
  if (o.correction != Correction::kNone || !o.clicks.empty()) {
    if (o.track_loss.release) col += "+release";
    if (o.track_loss.min_ncc > 0) {
      char b[32];
      std::snprintf(b, sizeof b, "+ncc%g", o.track_loss.min_ncc);
      col += b;
      if (o.track_loss.template_side != 11) col += "/" + std::to_string(o.track_loss.template_side);
    }
  }
  return col;
}
}  // namespace

OverrideSelection parse_override(const std::string& spec, const std::vector<std::string>& names,
                                 const std::vector<uint8_t>& dynamic, const std::vector<std::string>& cameras) {
  OverrideSelection sel;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    std::string item = spec.substr(start, comma - start);
    start = comma + 1;
    if (item.empty()) {
      if (comma == spec.size()) break;
      throw Error("empty item in --override '" + spec + "'");
    }
    int cam = -1;
    const size_t at = item.find('@');
    if (at != std::string::npos) {
      const std::string cname = item.substr(at + 1);
      item = item.substr(0, at);
      for (size_t c = 0; c < cameras.size(); ++c)
        if (cameras[c] == cname || cname == std::to_string(c)) cam = static_cast<int>(c);
      if (cam < 0) throw Error("--override: the policy has no camera '" + cname + "'");
    }
    std::vector<int> ks;
    if (item == "all" || item == "dynamic" || item == "static") {
      for (size_t k = 0; k < names.size(); ++k)
        if (item == "all" || (item == "dynamic") == (dynamic[k] != 0)) ks.push_back(static_cast<int>(k));
    } else {
      int found = -1;
      for (size_t k = 0; k < names.size(); ++k)
        if (names[k] == item) found = static_cast<int>(k);
      if (found < 0 && !item.empty() && item.find_first_not_of("0123456789") == std::string::npos) {
        const int idx = std::stoi(item);
        if (idx < static_cast<int>(names.size())) found = idx;
      }
      if (found < 0) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        throw Error("--override: no keypoint '" + item + "' (this task has " + list + ", or indices 0.." +
                    std::to_string(names.size() - 1) + ")");
      }
      ks.push_back(found);
    }
    for (int k : ks) sel.items.emplace_back(cam, k);
    if (comma == spec.size()) break;
  }
  return sel;
}

uint64_t env_seed(const RolloutSpec& s) {
  return mix(mix(s.seed, static_cast<uint64_t>(s.condition) * 1000 + s.world_idx), 0x5EEDull + s.rollout_index);
}
uint64_t click_seed(const RolloutSpec& s) { return mix(env_seed(s), 0xC11Cull); }

Overrides first_frame_overrides(const PolicyInfo& info, const std::vector<std::vector<double>>& truth_px,
                                const std::vector<uint8_t>& dynamic, const RolloutOptions& o, uint64_t seed) {
  const int C = static_cast<int>(info.cameras.size()), K = info.keypoints;
  Overrides ov;
  ov.px.assign(static_cast<size_t>(C * K * 2), 0.0);
  ov.mask.assign(static_cast<size_t>(C * K), 0);
  ov.dynamic = dynamic;
  Gauss g{seed};
  if (o.correction == Correction::kOracle) {
    for (const auto& [cam, k] : o.selection.items) {
      require(k >= 0 && k < K && cam < C,
              "oracle correction: keypoint " + std::to_string(k) + " is not one of the policy's " + std::to_string(K));
      for (int c = 0; c < C; ++c) {
        if (cam >= 0 && cam != c) continue;
        double u = truth_px[c][2 * k], v = truth_px[c][2 * k + 1];
        const double nu = g.next(), nv = g.next();  // drawn even at sigma 0: same stream
        u += o.click_noise_px * nu;
        v += o.click_noise_px * nv;
        // A person clicks inside the image: noisy clicks are clamped to it.
        u = std::min(std::max(u, 0.0), info.width - 1.0);
        v = std::min(std::max(v, 0.0), info.height - 1.0);
        ov.px[2 * (c * K + k)] = u;
        ov.px[2 * (c * K + k) + 1] = v;
        ov.mask[c * K + k] = 1;
      }
    }
  }
  for (const Click& cl : o.clicks) {
    require(cl.camera >= 0 && cl.camera < C && cl.keypoint >= 0 && cl.keypoint < K, "click: no such camera/keypoint");
    require(std::isfinite(cl.u) && std::isfinite(cl.v) && cl.u >= 0 && cl.v >= 0 && cl.u <= info.width - 1 &&
                cl.v <= info.height - 1,
            "click (" + std::to_string(cl.u) + ", " + std::to_string(cl.v) + ") is outside the " +
                std::to_string(info.width) + "x" + std::to_string(info.height) + " image");
    ov.px[2 * (cl.camera * K + cl.keypoint)] = cl.u;
    ov.px[2 * (cl.camera * K + cl.keypoint) + 1] = cl.v;
    ov.mask[cl.camera * K + cl.keypoint] = 1;
  }
  return ov;
}

void check_policy_for_task(const PolicyInfo& info, const std::string& task) {
  if (!info.task.empty())
    require(info.task == task, info.path + " is a model for task '" + info.task + "', not '" + task + "'");
  sim::EnvOptions eo;
  eo.render = false;
  sim::Env env(task, sim::Condition::Id, 0, 0, eo);
  env.reset();  // the task exists after reset
  const int K = static_cast<int>(env.keypoints().size());
  require(!info.predicts_keypoints || info.keypoints == K,
          info.path + " has " + std::to_string(info.keypoints) + " keypoints per camera, task '" + task + "' has " +
              std::to_string(K));
  require(info.state_dim == sim::kStateDim && info.action_dim == sim::kStateDim,
          info.path + ": state/action size " + std::to_string(info.state_dim) + "/" + std::to_string(info.action_dim) +
              " does not match the arm's " + std::to_string(sim::kStateDim));
  for (const std::string& c : info.cameras) sim::make_camera(c, info.width, info.height);  // throws if unknown
}

RolloutResult run_rollout(EvalPolicy& policy, const RolloutSpec& spec, const RolloutOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const PolicyInfo& info = policy.info();
  sim::EnvOptions eo;
  eo.width = info.width;
  eo.height = info.height;
  eo.cameras = info.cameras;
  sim::Env env(spec.task, spec.condition, spec.world_idx, env_seed(spec), eo);
  sim::Observation obs = env.reset();
  std::vector<std::string> names;
  std::vector<uint8_t> dynamic;
  for (const sim::KeypointSpec& k : env.keypoints()) {
    names.push_back(k.name);
    dynamic.push_back(k.dynamic ? 1 : 0);
  }
  // truth: the projected keypoints of that observation, given only in the truth-tracking study.
  auto frame_of = [&](const sim::Observation& ob, const std::vector<double>& truth = {}) {
    Frame f;
    for (const auto& img : ob.rgb) f.rgb.push_back(img.data());
    f.state.assign(ob.state.data(), ob.state.data() + ob.state.size());
    f.truth_px = truth;
    return f;
  };
  auto truth_now = [&]() {
    std::vector<double> flat;
    if (!o.track_truth) return flat;
    for (const std::vector<double>& cam : truth_pixels(env)) flat.insert(flat.end(), cam.begin(), cam.end());
    return flat;
  };

  RolloutOptions ro = o;
  if (o.correction == Correction::kInteractive) {
    const std::vector<double> pred = policy.predict_keypoints(frame_of(obs));
    std::vector<Click> clicks = interactive_clicks(info, obs.rgb, pred, names);
    ro.clicks.insert(ro.clicks.end(), clicks.begin(), clicks.end());
  }
  Overrides ov;
  if (ro.correction != Correction::kNone || !ro.clicks.empty())
    ov = first_frame_overrides(info, truth_pixels(env), dynamic, ro, click_seed(spec));
  policy.set_track_loss(o.track_loss);
  policy.reset(ov);
  if (o.track_noise_px > 0) policy.set_keypoint_noise(o.track_noise_px, mix(click_seed(spec), 0x7EACull));

  std::unique_ptr<OverlayVideo> video;
  if (!o.video_path.empty()) video = std::make_unique<OverlayVideo>(o.video_path, info.width, info.height, o.video_scale);

  // Per-step trace (diagnosing a policy's failures): the measured state, the executed action, the
  // TCP position, the task's subgoal, and per camera and keypoint the projected truth, the
  // prediction and the override of the latest policy call (NaN where there is none).
  std::unique_ptr<std::ofstream> trace;
  const size_t C = info.cameras.size(), K = names.size();
  if (!o.trace_path.empty()) {
    trace = std::make_unique<std::ofstream>(o.trace_path);
    require(trace->good(), "cannot write " + o.trace_path);
    *trace << "step,chunk";
    for (int j = 0; j < sim::kStateDim; ++j) *trace << ",state" << j;
    for (int j = 0; j < sim::kStateDim; ++j) *trace << ",action" << j;
    *trace << ",tcp_x,tcp_y,tcp_z,subgoal";
    for (size_t c = 0; c < C; ++c)
      for (size_t k = 0; k < K; ++k)
        for (const char* what : {"true", "pred", "ovr"})
          *trace << ',' << names[k] << '@' << info.cameras[c] << '_' << what << "_u," << names[k] << '@'
                 << info.cameras[c] << '_' << what << "_v";
    *trace << "\n";
    trace->precision(6);
  }
  auto trace_keypoints = [&](const StepResult& r) {
    const std::vector<std::vector<double>> truth = truth_pixels(env);
    for (size_t c = 0; c < C; ++c)
      for (size_t k = 0; k < K; ++k) {
        const size_t i = c * K + k;
        const bool on = i < r.override_on.size() && r.override_on[i];
        *trace << ',' << truth[c][2 * k] << ',' << truth[c][2 * k + 1];
        if (r.keypoints_px.size() > 2 * i + 1)
          *trace << ',' << r.keypoints_px[2 * i] << ',' << r.keypoints_px[2 * i + 1];
        else
          *trace << ",nan,nan";
        if (on)
          *trace << ',' << r.override_px[2 * i] << ',' << r.override_px[2 * i + 1];
        else
          *trace << ",nan,nan";
      }
  };

  const uint64_t noise_base = mix(env_seed(spec), 0xD1FFull);
  int chunk = 0;
  bool success = false, subgoal = false;
  // Mean distance of predicted / overridden keypoints to the projected truth, per policy call.
  double kp_err0 = NAN, kp_sum = 0, track_sum = 0;
  int kp_calls = 0, track_n = 0;
  // Layout of keypoints_px / override_px: [C][K][u, v]; override_on: [C][K]. A policy whose
  // vectors do not cover every camera and keypoint has no error recorded.
  auto keypoint_errors = [&](const StepResult& r) {
    const std::vector<std::vector<double>> truth = truth_pixels(env);
    auto distance = [&](const std::vector<double>& px, size_t c, size_t k) {
      return std::hypot(px[(c * K + k) * 2] - truth[c][k * 2], px[(c * K + k) * 2 + 1] - truth[c][k * 2 + 1]);
    };
    if (r.keypoints_px.size() >= C * K * 2 && C * K > 0) {
      double sum = 0;
      for (size_t c = 0; c < C; ++c)
        for (size_t k = 0; k < K; ++k) sum += distance(r.keypoints_px, c, k);
      const double e = sum / static_cast<double>(C * K);
      if (kp_calls == 0) kp_err0 = e;
      kp_sum += e;
      ++kp_calls;
    }
    if (r.override_on.size() < C * K || r.override_px.size() < C * K * 2) return;
    for (size_t c = 0; c < C; ++c)
      for (size_t k = 0; k < K; ++k)
        if (r.override_on[c * K + k]) {
          track_sum += distance(r.override_px, c, k);
          ++track_n;
        }
  };
  sim::Observation prev_obs;
  std::vector<double> prev_truth;
  bool have_prev = false;
  while (!env.done() && !success) {
    // The history frame (the control step before this one), then the chunk on the newest frame.
    if (have_prev && info.action_execute > 1) policy.observe(frame_of(prev_obs, prev_truth));
    StepResult r = policy.act(frame_of(obs, truth_now()), mix(noise_base, static_cast<uint64_t>(chunk++)));
    keypoint_errors(r);
    if (video) video->add(obs.rgb[0], r.keypoints_px, r.override_px, r.override_on, info.keypoints);
    // The chunk starts at the oldest observation step (training's convention, DP's): its entry
    // obs_horizon - 1 is the action for the current frame, so execution starts there.
    const int first = std::max(0, info.obs_horizon - 1);
    const int n = std::min(info.action_execute, info.action_horizon - first);
    for (int i = 0; i < n && !env.done(); ++i) {
      sim::Action a;
      for (int j = 0; j < sim::kStateDim; ++j)
        a[j] = r.actions[static_cast<size_t>(first + i) * info.action_dim + j];
      if (trace) {
        *trace << env.steps() << ',' << chunk - 1;
        for (int j = 0; j < sim::kStateDim; ++j) *trace << ',' << obs.state[j];
        for (int j = 0; j < sim::kStateDim; ++j) *trace << ',' << a[j];
        const Eigen::Vector3d tcp = env.arm().tcp_pose().translation();
        *trace << ',' << tcp.x() << ',' << tcp.y() << ',' << tcp.z() << ',' << (env.task().subgoal() ? 1 : 0);
        trace_keypoints(r);
        *trace << '\n';
      }
      prev_obs = obs;
      prev_truth = truth_now();
      have_prev = true;
      obs = env.step(a);
      subgoal = subgoal || env.task().subgoal();
      if (env.success()) {
        success = true;
        break;
      }
      // Frames inside the chunk: tracked (the last one is observed into the history next loop).
      if (i + 2 < n) {
        policy.track(frame_of(obs, truth_now()));
        if (video) video->add(obs.rgb[0], {}, {}, {}, info.keypoints);
      }
    }
  }
  if (video) video->finish();
  RolloutResult res;
  res.spec = spec;
  res.policy_path = info.path;
  res.kind = info.kind;
  res.variant = info.variant;
  res.correction = correction_column(o);
  res.training_seed = info.training_seed;
  res.success = success || env.success();
  res.steps = env.steps();
  res.lost_track_frames = policy.lost_track_frames();
  res.subgoal = subgoal || res.success;
  res.kp_err0_px = kp_err0;
  res.kp_err_px = kp_calls ? kp_sum / kp_calls : NAN;
  res.track_err_px = track_n ? track_sum / track_n : NAN;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

namespace {

// Per-rollout video path: the first rollout of each policy file x condition.
RolloutOptions options_for(const RolloutOptions& o, const RolloutSpec& s) {
  RolloutOptions ro = o;
  ro.video_path.clear();
  ro.trace_path.clear();
  const std::string stem = s.task + "_p" + std::to_string(s.policy_index) + "_" + sim::condition_name(s.condition) +
                           "_" + correction_column(o);
  if (!o.video_dir.empty() && s.rollout_index == 0) ro.video_path = o.video_dir + "/" + stem + ".avi";
  if (!o.trace_dir.empty() && s.rollout_index == 0) ro.trace_path = o.trace_dir + "/" + stem + ".csv";
  return ro;
}

void write_all(int fd, const std::string& s) {
  size_t off = 0;
  while (off < s.size()) {
    const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
    if (n <= 0) return;
    off += static_cast<size_t>(n);
  }
}

}  // namespace

// ODE's default stepping threading implementation is one process-wide instance, so two worlds
// stepped from two threads race (ODE asserts). Rollouts therefore run in forked worker processes
// (rollout i on worker i % workers), which report one line per rollout through a pipe.
std::vector<RolloutResult> run_rollouts(const std::vector<std::string>& paths, const std::vector<RolloutSpec>& specs,
                                        const RolloutOptions& o, int threads,
                                        const std::function<void(int, int)>& on_done) {
  if (o.correction == Correction::kInteractive) threads = 1;  // one window at a time
  threads = std::max(1, std::min<int>(threads, static_cast<int>(specs.size())));
  std::vector<RolloutResult> results(specs.size());
  int done = 0, ok = 0;
  if (threads == 1) {
    // One OpenMP thread, as in the workers: a rollout's float numbers then do not depend on the
    // machine's core count (OMP_NUM_THREADS) or on --threads.
    struct OmpThreads {  // restored on return and on a throw
      int saved = omp_get_max_threads();
      OmpThreads() { omp_set_num_threads(1); }
      ~OmpThreads() { omp_set_num_threads(saved); }
    } one_thread;
    std::vector<std::unique_ptr<EvalPolicy>> pol(paths.size());
    for (size_t i = 0; i < specs.size(); ++i) {
      const int p = specs[i].policy_index;
      if (!pol[p]) pol[p] = load_policy(paths[p], o.sampling);
      results[i] = run_rollout(*pol[p], specs[i], options_for(o, specs[i]));
      ++done;
      ok += results[i].success ? 1 : 0;
      if (on_done) on_done(done, ok);
    }
    return results;
  }
  std::vector<PolicyInfo> infos;
  for (const std::string& p : paths) infos.push_back(load_policy(p, o.sampling)->info());
  std::fflush(stdout);
  std::fflush(stderr);
  std::vector<int> fds;
  std::vector<pid_t> pids;
  for (int w = 0; w < threads; ++w) {
    int fd[2];
    require(::pipe(fd) == 0, "pipe() failed");
    const pid_t pid = ::fork();
    require(pid >= 0, "fork() failed");
    if (pid == 0) {
      ::close(fd[0]);
      omp_set_num_threads(1);
      try {
        std::vector<std::unique_ptr<EvalPolicy>> pol(paths.size());
        for (size_t i = static_cast<size_t>(w); i < specs.size(); i += static_cast<size_t>(threads)) {
          const int p = specs[i].policy_index;
          if (!pol[p]) pol[p] = load_policy(paths[p], o.sampling);
          const RolloutResult r = run_rollout(*pol[p], specs[i], options_for(o, specs[i]));
          char line[256];
          std::snprintf(line, sizeof line, "R %zu %d %d %d %d %.17g %.17g %.17g %.6f\n", i, r.success ? 1 : 0, r.steps,
                        r.lost_track_frames, r.subgoal ? 1 : 0, r.kp_err0_px, r.kp_err_px, r.track_err_px, r.wall_s);
          write_all(fd[1], line);
        }
      } catch (const std::exception& e) {
        std::string msg = e.what();
        for (char& c : msg)
          if (c == '\n') c = ' ';
        write_all(fd[1], "E " + msg + "\n");
        ::close(fd[1]);
        ::_exit(1);
      }
      ::close(fd[1]);
      ::_exit(0);
    }
    ::close(fd[1]);
    fds.push_back(fd[0]);
    pids.push_back(pid);
  }
  std::string first_error;
  std::vector<std::string> buf(fds.size());
  std::vector<bool> open(fds.size(), true);
  int open_count = static_cast<int>(fds.size());
  while (open_count > 0) {
    fd_set set;
    FD_ZERO(&set);
    int maxfd = -1;
    for (size_t w = 0; w < fds.size(); ++w)
      if (open[w]) {
        FD_SET(fds[w], &set);
        maxfd = std::max(maxfd, fds[w]);
      }
    if (::select(maxfd + 1, &set, nullptr, nullptr, nullptr) < 0) continue;
    for (size_t w = 0; w < fds.size(); ++w) {
      if (!open[w] || !FD_ISSET(fds[w], &set)) continue;
      char tmp[4096];
      const ssize_t n = ::read(fds[w], tmp, sizeof tmp);
      if (n <= 0) {
        open[w] = false;
        --open_count;
        ::close(fds[w]);
        continue;
      }
      buf[w].append(tmp, static_cast<size_t>(n));
      size_t nl;
      while ((nl = buf[w].find('\n')) != std::string::npos) {
        const std::string line = buf[w].substr(0, nl);
        buf[w].erase(0, nl + 1);
        if (line.rfind("E ", 0) == 0) {
          if (first_error.empty()) first_error = line.substr(2);
          continue;
        }
        size_t i = 0;
        int succ = 0, steps = 0, lost = 0, sub = 0;
        double wall = 0, e0 = NAN, e = NAN, et = NAN;
        if (std::sscanf(line.c_str(), "R %zu %d %d %d %d %lf %lf %lf %lf", &i, &succ, &steps, &lost, &sub, &e0, &e, &et,
                        &wall) != 9 ||
            i >= specs.size())
          continue;
        RolloutResult& r = results[i];
        const PolicyInfo& info = infos[specs[i].policy_index];
        r.spec = specs[i];
        r.policy_path = info.path;
        r.kind = info.kind;
        r.variant = info.variant;
        r.training_seed = info.training_seed;
        r.correction = correction_column(o);
        r.success = succ != 0;
        r.steps = steps;
        r.lost_track_frames = lost;
        r.subgoal = sub != 0;
        r.kp_err0_px = e0;
        r.kp_err_px = e;
        r.track_err_px = et;
        r.wall_s = wall;
        ++done;
        ok += r.success ? 1 : 0;
        if (on_done) on_done(done, ok);
      }
    }
  }
  bool crashed = false;
  for (pid_t pid : pids) {
    int st = 0;
    ::waitpid(pid, &st, 0);
    if (!WIFEXITED(st)) crashed = true;
  }
  if (!first_error.empty()) throw Error(first_error);
  require(!crashed && done == static_cast<int>(specs.size()),
          "an evaluation worker process died (" + std::to_string(done) + "/" + std::to_string(specs.size()) +
              " rollouts reported)");
  return results;
}

}  // namespace dpga::eval
