// Interactive first-frame correction: an OpenCV window with the first frame enlarged and the
// predicted keypoints drawn; keys 0-9 pick the keypoint to place (default: the next one), a left
// click places it, Enter starts the rollout, Esc aborts.
#include <cstdlib>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/rollout.h"
#include "eval/video_overlay.h"
#include "util/error.h"

namespace dpga::eval {

namespace {
struct UiState {
  int scale = 6, selected = 0, K = 0, W = 0, H = 0;
  std::vector<Click> clicks;
};
}  // namespace

std::vector<Click> interactive_clicks(const PolicyInfo& info, const std::vector<std::vector<uint8_t>>& rgb,
                                      const std::vector<double>& predicted_px,
                                      const std::vector<std::string>& names) {
  const char* display = std::getenv("DISPLAY");
  require(display != nullptr && *display != '\0',
          "--correct interactive needs a display ($DISPLAY is not set); use --correct oracle or --click");
  UiState ui;
  ui.K = info.keypoints;
  ui.W = info.width;
  ui.H = info.height;
  const std::string win = "dpga eval: click keypoints (0-9 select, Enter = start)";
  cv::namedWindow(win, cv::WINDOW_AUTOSIZE);
  cv::setMouseCallback(win, [](int ev, int x, int y, int, void* p) {
    auto* s = static_cast<UiState*>(p);
    if (ev != cv::EVENT_LBUTTONDOWN) return;
    const double u = static_cast<double>(x) / s->scale - 0.5, v = static_cast<double>(y) / s->scale - 0.5;
    if (u < 0 || v < 0 || u > s->W - 1 || v > s->H - 1) return;  // outside the image: ignored
    s->clicks.push_back({0, s->selected, u, v});
    s->selected = (s->selected + 1) % s->K;
  }, &ui);
  for (;;) {
    std::vector<double> ovr(2 * ui.K, 0.0);
    std::vector<uint8_t> on(ui.K, 0);
    for (const Click& c : ui.clicks) {
      ovr[2 * c.keypoint] = c.u;
      ovr[2 * c.keypoint + 1] = c.v;
      on[c.keypoint] = 1;
    }
    std::vector<uint8_t> b = overlay_bgr(rgb[0], ui.W, ui.H, ui.scale, predicted_px, ovr, on, ui.K);
    cv::Mat m(ui.H * ui.scale, ui.W * ui.scale, CV_8UC3, b.data());
    cv::putText(m, "placing: " + names[ui.selected], {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {255, 255, 255}, 1);
    cv::imshow(win, m);
    const int key = cv::waitKey(30);
    if (key == 13 || key == 10) break;
    if (key == 27) {
      cv::destroyWindow(win);
      throw Error("interactive correction aborted (Esc)");
    }
    if (key >= '0' && key <= '9' && key - '0' < ui.K) ui.selected = key - '0';
  }
  cv::destroyWindow(win);
  return ui.clicks;
}

}  // namespace dpga::eval
