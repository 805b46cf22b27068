#include "data/tracker.h"

#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "util/error.h"

namespace dpga::data {

namespace {
cv::Mat to_tracking_image(const uint8_t* rgb, int w, int h, bool color) {
  cv::Mat m(h, w, CV_8UC3, const_cast<uint8_t*>(rgb));
  if (color) return m.clone();
  cv::Mat gray;
  cv::cvtColor(m, gray, cv::COLOR_RGB2GRAY);
  return gray;
}

bool inside(const cv::Point2f& p, int w, int h, double border) {
  return std::isfinite(p.x) && std::isfinite(p.y) && p.x >= border && p.y >= border && p.x <= w - 1 - border &&
         p.y <= h - 1 - border;
}

std::vector<TrackStep> track_images_from(const cv::Mat& prev, const cv::Mat& next,
                                         const std::vector<Eigen::Vector2d>& points,
                                         const std::vector<Eigen::Vector2d>& initial, const TrackerParams& prm);

std::vector<TrackStep> track_images(const cv::Mat& prev, const cv::Mat& next, const std::vector<Eigen::Vector2d>& points,
                                    const TrackerParams& prm) {
  return track_images_from(prev, next, points, {}, prm);
}

// As above; `initial` (same size as points, or empty) seeds the forward search.
std::vector<TrackStep> track_images_from(const cv::Mat& prev, const cv::Mat& next, const std::vector<Eigen::Vector2d>& points,
                                         const std::vector<Eigen::Vector2d>& initial, const TrackerParams& prm) {
  std::vector<TrackStep> out(points.size());
  if (points.empty()) return out;
  std::vector<cv::Point2f> p0, p1, pb;
  for (const Eigen::Vector2d& p : points) p0.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  for (const Eigen::Vector2d& p : initial) p1.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  std::vector<uchar> st_f, st_b;
  std::vector<float> err_f, err_b;
  const cv::Size win(prm.window, prm.window);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, prm.max_iterations, prm.epsilon);
  cv::calcOpticalFlowPyrLK(prev, next, p0, p1, st_f, err_f, win, prm.levels, crit,
                           initial.empty() ? 0 : cv::OPTFLOW_USE_INITIAL_FLOW, prm.min_eig);
  // Backward pass from the forward result, without a prior: a consistent track returns to
  // where it started.
  cv::calcOpticalFlowPyrLK(next, prev, p1, pb, st_b, err_b, win, prm.levels, crit, 0, prm.min_eig);
  const int w = prev.cols, h = prev.rows;
  for (size_t i = 0; i < points.size(); ++i) {
    TrackStep& s = out[i];
    s.pos = Eigen::Vector2d(p1[i].x, p1[i].y);
    s.fb_error = std::hypot(double(pb[i].x) - p0[i].x, double(pb[i].y) - p0[i].y);
    if (!std::isfinite(s.fb_error)) s.fb_error = INFINITY;
    s.ok = st_f[i] && st_b[i] && s.fb_error <= prm.fb_threshold && inside(p1[i], w, h, prm.border);
  }
  return out;
}
// NCC of the (window x window) patches of a around pa and b around pb, sub-pixel (bilinear).
double patch_ncc(const cv::Mat& a, const Eigen::Vector2d& pa, const cv::Mat& b, const Eigen::Vector2d& pb, int window) {
  cv::Mat wa, wb;
  cv::getRectSubPix(a, cv::Size(window, window), cv::Point2f(float(pa.x()), float(pa.y())), wa, CV_32F);
  cv::getRectSubPix(b, cv::Size(window, window), cv::Point2f(float(pb.x()), float(pb.y())), wb, CV_32F);
  cv::Mat r;
  cv::matchTemplate(wb, wa, r, cv::TM_CCOEFF_NORMED);
  return r.at<float>(0, 0);
}
}  // namespace

void validate_tracker_params(const TrackerParams& p) {
  require(p.window >= 3 && p.window <= 101 && p.window % 2 == 1,
          "LK window must be odd and in 3..101 (got " + std::to_string(p.window) + ")");
  require(p.levels >= 0 && p.levels <= 6, "LK pyramid levels must be in 0..6 (got " + std::to_string(p.levels) + ")");
  require(p.max_iterations >= 1, "LK iterations must be >= 1");
  require(p.epsilon > 0, "LK epsilon must be > 0");
  require(p.fb_threshold > 0, "forward-backward threshold must be > 0 px");
  require(p.min_eig >= 0, "min eigenvalue threshold must be >= 0");
  require(p.border >= 0, "border margin must be >= 0 px");
  require(p.anchor_jump >= 0, "anchor jump must be >= 0 px");
  require(p.min_template_ncc >= 0 && p.min_template_ncc <= 1, "template NCC threshold must be in 0..1");
  require(p.min_step_ncc >= 0 && p.min_step_ncc <= 1, "step NCC threshold must be in 0..1");
}

std::vector<TrackStep> track_points(const uint8_t* prev, const uint8_t* next, int width, int height,
                                    const std::vector<Eigen::Vector2d>& points, const TrackerParams& params) {
  validate_tracker_params(params);
  return track_images(to_tracking_image(prev, width, height, params.color),
                      to_tracking_image(next, width, height, params.color), points, params);
}

void annotate_camera(Episode& ep, int cam, const FirstFrameClicks& clicks, const TrackerParams& params) {
  validate_tracker_params(params);
  const int T = ep.num_steps(), K = ep.num_keypoints();
  require(cam >= 0 && cam < static_cast<int>(ep.cameras.size()), "camera index " + std::to_string(cam) + " out of range");
  require(static_cast<int>(clicks.size()) == K,
          "expected " + std::to_string(K) + " clicks, got " + std::to_string(clicks.size()));
  require(T >= 1 && ep.rgb.size() > static_cast<size_t>(cam) && !ep.rgb[cam].empty(),
          "camera '" + ep.cameras[cam].name + "' has no frames to annotate");
  if (ep.camera_keypoints.size() != ep.cameras.size()) fill_projected_truth(ep);
  const sim::Camera& camera = ep.cameras[cam];
  CameraKeypoints& ck = ep.camera_keypoints[cam];
  ck.annotated = RowMatrixXd::Zero(T, 2 * K);
  ck.status.assign(static_cast<size_t>(T) * K, uint8_t(KeypointStatus::kMissing));
  auto set = [&](int t, int k, const Eigen::Vector2d& p, KeypointStatus s) {
    ck.annotated(t, 2 * k) = p.x();
    ck.annotated(t, 2 * k + 1) = p.y();
    ck.status[static_cast<size_t>(t) * K + k] = uint8_t(s);
  };
  std::vector<int> live;  // dynamic keypoints still tracked
  std::vector<Eigen::Vector2d> last(K, Eigen::Vector2d::Zero());
  for (int k = 0; k < K; ++k) {
    if (!clicks[k]) continue;
    const Eigen::Vector2d& c = *clicks[k];
    require(std::isfinite(c.x()) && std::isfinite(c.y()) && camera.inside(c),
            "click for keypoint '" + ep.keypoints[k].name + "' is outside the " + std::to_string(camera.width) + "x" +
                std::to_string(camera.height) + " image");
    set(0, k, c, KeypointStatus::kClicked);
    last[k] = c;
    if (ep.keypoints[k].dynamic)
      live.push_back(k);
    else
      for (int t = 1; t < T; ++t) set(t, k, c, KeypointStatus::kStatic);
  }
  if (live.empty()) return;
  cv::Mat prev = to_tracking_image(ep.frame(cam, 0), camera.width, camera.height, params.color);
  const cv::Mat first = prev;
  std::vector<bool> lost(K, false);
  for (int t = 1; t < T; ++t) {
    cv::Mat next = to_tracking_image(ep.frame(cam, t), camera.width, camera.height, params.color);
    std::vector<Eigen::Vector2d> pts;
    std::vector<int> ids;
    for (int k : live)
      if (!lost[k]) {
        pts.push_back(last[k]);
        ids.push_back(k);
      }
    std::vector<TrackStep> steps = track_images(prev, next, pts, params);
    if (params.anchor_jump > 0) {
      std::vector<Eigen::Vector2d> origin, guess;
      for (size_t i = 0; i < ids.size(); ++i) {
        origin.push_back(*clicks[ids[i]]);
        guess.push_back(steps[i].pos);
      }
      std::vector<TrackStep> anchored = track_images_from(first, next, origin, guess, params);
      for (size_t i = 0; i < ids.size(); ++i)
        if (steps[i].ok && anchored[i].ok && (anchored[i].pos - steps[i].pos).norm() <= params.anchor_jump)
          steps[i].pos = anchored[i].pos;
    }
    if (params.min_step_ncc > 0)
      for (size_t i = 0; i < ids.size(); ++i)
        if (steps[i].ok && patch_ncc(prev, pts[i], next, steps[i].pos, params.window) < params.min_step_ncc)
          steps[i].ok = false;
    if (params.min_template_ncc > 0)
      for (size_t i = 0; i < ids.size(); ++i)
        if (steps[i].ok && patch_ncc(first, *clicks[ids[i]], next, steps[i].pos, params.window) < params.min_template_ncc)
          steps[i].ok = false;
    for (size_t i = 0; i < ids.size(); ++i) {
      const int k = ids[i];
      if (steps[i].ok) {
        last[k] = steps[i].pos;
      } else {
        lost[k] = true;
      }
    }
    for (int k : live) set(t, k, last[k], lost[k] ? KeypointStatus::kLost : KeypointStatus::kTracked);
    prev = next;
  }
}

}  // namespace dpga::data
