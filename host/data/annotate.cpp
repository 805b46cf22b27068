#include "data/annotate.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dpga::data {

namespace {
uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// Uniform in (0, 1).
double uniform01(uint64_t& state) { return (static_cast<double>(splitmix64(state) >> 11) + 0.5) * 0x1.0p-53; }
// Box-Muller: written out so the noise is the same with every standard library.
Eigen::Vector2d gaussian2(uint64_t& state) {
  double r = std::sqrt(-2.0 * std::log(uniform01(state)));
  double a = 2.0 * M_PI * uniform01(state);
  return Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
}
}  // namespace

FirstFrameClicks oracle_clicks(const Episode& ep, int cam, const OracleClickOptions& opt) {
  require(opt.noise_px >= 0 && std::isfinite(opt.noise_px), "click noise must be >= 0 px");
  require(cam >= 0 && cam < static_cast<int>(ep.cameras.size()), "camera index " + std::to_string(cam) + " out of range");
  require(ep.num_steps() >= 1, "episode has no frames");
  Episode tmp;
  const RowMatrixXd* truth = nullptr;
  if (ep.camera_keypoints.size() == ep.cameras.size() && ep.camera_keypoints[cam].truth.rows() == ep.num_steps()) {
    truth = &ep.camera_keypoints[cam].truth;
  } else {
    tmp.time = {0.0};
    tmp.keypoints = ep.keypoints;
    tmp.keypoints_world = ep.keypoints_world.topRows(1);
    tmp.cameras = {ep.cameras[cam]};
    fill_projected_truth(tmp);
    truth = &tmp.camera_keypoints[0].truth;
  }
  const sim::Camera& c = ep.cameras[cam];
  FirstFrameClicks clicks(ep.keypoints.size());
  for (int k = 0; k < ep.num_keypoints(); ++k) {
    Eigen::Vector2d p((*truth)(0, 2 * k), (*truth)(0, 2 * k + 1));
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !c.inside(p)) continue;
    uint64_t state = opt.seed;
    uint64_t mix = splitmix64(state) ^ (static_cast<uint64_t>(ep.episode_index) * 0x100000001B3ull);
    mix = splitmix64(mix) ^ (static_cast<uint64_t>(cam) << 32 | static_cast<uint32_t>(k));
    state = splitmix64(mix);
    p += opt.noise_px * gaussian2(state);
    p.x() = std::clamp(p.x(), 0.0, c.width - 1.0);
    p.y() = std::clamp(p.y(), 0.0, c.height - 1.0);
    clicks[k] = p;
  }
  return clicks;
}

ClickSession::ClickSession(std::vector<KeypointInfo> keypoints, int width, int height)
    : keypoints_(std::move(keypoints)), width_(width), height_(height), clicks_(keypoints_.size()) {}

void ClickSession::click(double u, double v) {
  if (state_ != State::kClicking || current_ >= static_cast<int>(keypoints_.size())) return;
  clicks_[current_] = Eigen::Vector2d(std::clamp(u, 0.0, width_ - 1.0), std::clamp(v, 0.0, height_ - 1.0));
  ++current_;
}

void ClickSession::key(int code) {
  if (state_ != State::kClicking || code < 0) return;
  const int c = code & 0xff;
  const int K = static_cast<int>(keypoints_.size());
  if (c == 'u' || c == 'U') {
    if (current_ > 0) {
      --current_;
      clicks_[current_].reset();
    }
  } else if (c == 's' || c == 'S') {
    if (current_ < K) {
      clicks_[current_].reset();
      ++current_;
    }
  } else if (c == 'n' || c == 'N' || c == '\r' || c == '\n') {
    for (int k = current_; k < K; ++k) clicks_[k].reset();
    current_ = K;
    state_ = State::kAccepted;
  } else if (c == 'q' || c == 'Q' || c == 27) {
    state_ = State::kAborted;
  }
}

std::string ClickSession::prompt() const {
  const int K = static_cast<int>(keypoints_.size());
  if (current_ >= K) return "all keypoints set: n/Enter accept, u undo, q abort";
  const KeypointInfo& kp = keypoints_[current_];
  return "click '" + kp.name + "' (" + (kp.dynamic ? "dynamic" : "static") + ", " + std::to_string(current_ + 1) +
         "/" + std::to_string(K) + "): u undo, s skip, n accept, q abort";
}

}  // namespace dpga::data
