#include "data/tracker.h"

#include <algorithm>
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

// Best match of the frame-0 template (side `side`, centred on the click) in `next` among the
// positions within `radius` px of `around` whose template lies inside the image.
struct TemplateMatch {
  bool found = false;
  Eigen::Vector2d pos = Eigen::Vector2d::Zero();  // sub-pixel peak [px]
  double ncc = -1;                                // NCC at the best integer position
  double rival = -1;  // best NCC farther than half a template from it (a look-alike), -1 if none
};

TemplateMatch search_template(const cv::Mat& first, const Eigen::Vector2d& click, const cv::Mat& next,
                              const Eigen::Vector2d& around, double radius, int side) {
  const int half = side / 2, R = static_cast<int>(std::ceil(radius));
  // Candidates on integer pixels around the rounded position: the template is centred on the
  // (sub-pixel) click, so a match at pixel x puts the keypoint at x.
  const cv::Point centre(static_cast<int>(std::lround(around.x())), static_cast<int>(std::lround(around.y())));
  cv::Mat templ, area, score;
  cv::getRectSubPix(first, cv::Size(side, side), cv::Point2f(float(click.x()), float(click.y())), templ, CV_32F);
  cv::getRectSubPix(next, cv::Size(side + 2 * R, side + 2 * R), cv::Point2f(float(centre.x), float(centre.y)), area,
                    CV_32F);
  cv::matchTemplate(area, templ, score, cv::TM_CCOEFF_NORMED);  // (2R+1)^2, score(i, j) at centre + (j-R, i-R)
  // getRectSubPix replicates the border, which must not match: only windows inside the image.
  auto admissible = [&](int i, int j) {
    const int x = centre.x + j - R, y = centre.y + i - R;
    return (j - R) * (j - R) + (i - R) * (i - R) <= radius * radius && x >= half && y >= half &&
           x <= next.cols - 1 - half && y <= next.rows - 1 - half;
  };
  TemplateMatch m;
  int bi = -1, bj = -1;
  for (int i = 0; i < score.rows; ++i)
    for (int j = 0; j < score.cols; ++j)
      if (admissible(i, j) && score.at<float>(i, j) > m.ncc) m.ncc = score.at<float>(i, j), bi = i, bj = j;
  if (bi < 0) return m;
  for (int i = 0; i < score.rows; ++i)
    for (int j = 0; j < score.cols; ++j)
      if (admissible(i, j) && (i - bi) * (i - bi) + (j - bj) * (j - bj) > half * half)
        m.rival = std::max(m.rival, double(score.at<float>(i, j)));
  // Sub-pixel peak: a parabola through the score and its two neighbours, per axis.
  auto vertex = [](double lo, double mid, double hi) {
    const double curvature = lo - 2 * mid + hi;
    return curvature < 0 ? std::clamp(0.5 * (lo - hi) / curvature, -0.5, 0.5) : 0.0;
  };
  const double dx = bj > 0 && bj + 1 < score.cols
                        ? vertex(score.at<float>(bi, bj - 1), m.ncc, score.at<float>(bi, bj + 1))
                        : 0.0;
  const double dy = bi > 0 && bi + 1 < score.rows
                        ? vertex(score.at<float>(bi - 1, bj), m.ncc, score.at<float>(bi + 1, bj))
                        : 0.0;
  m.found = true;
  m.pos = Eigen::Vector2d(centre.x + bj - R + dx, centre.y + bi - R + dy);
  return m;
}

// Re-acquisition of a lost keypoint in `next` (TrackerParams::reacquire_*): the template search
// around `last`, then verification. Returns the verified position, or nullopt.
std::optional<Eigen::Vector2d> reacquire(const cv::Mat& first, const Eigen::Vector2d& click, const cv::Mat& next,
                                         const Eigen::Vector2d& last, const TrackerParams& prm) {
  // The search template is larger than the LK window: more context makes a repeated texture
  // (ring stripes) less ambiguous.
  const TemplateMatch m = search_template(first, click, next, last, prm.reacquire_radius, prm.reacquire_window);
  if (!m.found || m.ncc < prm.reacquire_ncc || m.ncc - m.rival < prm.reacquire_margin) return std::nullopt;
  // LK refinement from the frame-0 click, started at the peak, single level (the peak is within
  // a pixel), and its backward track to the click.
  const int w = prm.window;
  std::vector<cv::Point2f> p0{cv::Point2f(float(click.x()), float(click.y()))};
  std::vector<cv::Point2f> p1{cv::Point2f(float(m.pos.x()), float(m.pos.y()))}, pb{p0[0]};
  std::vector<uchar> st_f, st_b;
  std::vector<float> err;
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, prm.max_iterations, prm.epsilon);
  cv::calcOpticalFlowPyrLK(first, next, p0, p1, st_f, err, cv::Size(w, w), 0, crit, cv::OPTFLOW_USE_INITIAL_FLOW,
                           prm.min_eig);
  cv::calcOpticalFlowPyrLK(next, first, p1, pb, st_b, err, cv::Size(w, w), 0, crit, cv::OPTFLOW_USE_INITIAL_FLOW,
                           prm.min_eig);
  if (!st_f[0] || !st_b[0]) return std::nullopt;
  const Eigen::Vector2d refined(p1[0].x, p1[0].y);
  if (!refined.allFinite() || !inside(p1[0], next.cols, next.rows, prm.border)) return std::nullopt;
  if ((refined - m.pos).norm() > prm.reacquire_max_shift) return std::nullopt;
  if (std::hypot(double(pb[0].x) - p0[0].x, double(pb[0].y) - p0[0].y) > prm.fb_threshold) return std::nullopt;
  if (patch_ncc(first, click, next, refined, w) < prm.reacquire_ncc) return std::nullopt;
  return refined;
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
  require(p.reacquire_ncc >= 0 && p.reacquire_ncc <= 1, "re-acquisition NCC threshold must be in 0..1");
  require(p.reacquire_radius >= 1 && p.reacquire_radius <= 64, "re-acquisition radius must be in 1..64 px");
  require(p.reacquire_margin >= 0 && p.reacquire_margin <= 1, "re-acquisition NCC margin must be in 0..1");
  require(p.reacquire_max_shift > 0, "re-acquisition max shift must be > 0 px");
  require(p.drift_radius >= 0 && p.drift_radius <= 32, "drift check radius must be in 0..32 px");
  require(p.max_drift > 0, "drift limit must be > 0 px");
  require(p.reacquire_window >= p.window && p.reacquire_window <= 101 && p.reacquire_window % 2 == 1,
          "re-acquisition template must be odd, >= the LK window and <= 101 px (got " +
              std::to_string(p.reacquire_window) + ")");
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
  std::vector<bool> reacquired(K, false);  // tracked since a re-acquisition (until the next loss)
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
    if (params.drift_radius > 0)
      for (size_t i = 0; i < ids.size(); ++i)
        if (steps[i].ok) {
          const TemplateMatch m = search_template(first, *clicks[ids[i]], next, steps[i].pos, params.drift_radius,
                                                  params.reacquire_window);
          if (m.found && (m.pos - steps[i].pos).norm() > params.max_drift) steps[i].ok = false;
        }
    for (size_t i = 0; i < ids.size(); ++i) {
      const int k = ids[i];
      if (steps[i].ok) {
        last[k] = steps[i].pos;
      } else {
        lost[k] = true;
        reacquired[k] = false;
      }
    }
    // Keypoints lost before this frame: search for them (a keypoint lost in this very frame
    // waits for the next one, so a loss is never undone in the frame that caused it).
    if (params.reacquire_ncc > 0)
      for (int k : live) {
        if (!lost[k] || std::find(ids.begin(), ids.end(), k) != ids.end()) continue;
        if (std::optional<Eigen::Vector2d> found = reacquire(first, *clicks[k], next, last[k], params)) {
          last[k] = *found;
          lost[k] = false;
          reacquired[k] = true;
        }
      }
    for (int k : live)
      set(t, k, last[k],
          lost[k] ? KeypointStatus::kLost : reacquired[k] ? KeypointStatus::kReacquired : KeypointStatus::kTracked);
    prev = next;
  }
}

}  // namespace dpga::data
