// The OpenCV highgui window of `dpga annotate --interactive`; the click/undo/skip logic lives
// in ClickSession (annotate.cpp) so that it is tested without a display.
#include <cstdlib>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "data/annotate.h"
#include "util/error.h"

namespace dpga::data {

void require_display() {
  const char* d = std::getenv("DISPLAY");
  const char* w = std::getenv("WAYLAND_DISPLAY");
  if ((d == nullptr || *d == '\0') && (w == nullptr || *w == '\0'))
    throw Error("--interactive needs a display ($DISPLAY is not set); use --oracle on a headless machine");
}

namespace {
struct MouseState {
  ClickSession* session;
  int scale;
  bool dirty = true;
};

void on_mouse(int event, int x, int y, int, void* user) {
  auto* m = static_cast<MouseState*>(user);
  if (event != cv::EVENT_LBUTTONDOWN) return;
  // Window pixel (x, y) covers image pixel x / scale; its centre maps to continuous coordinates.
  m->session->click((x + 0.5) / m->scale - 0.5, (y + 0.5) / m->scale - 0.5);
  m->dirty = true;
}

cv::Mat draw(const Episode& ep, int cam, const ClickSession& s, int scale) {
  const sim::Camera& c = ep.cameras[cam];
  cv::Mat rgb(c.height, c.width, CV_8UC3, const_cast<uint8_t*>(ep.frame(cam, 0)));
  cv::Mat bgr, big;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::resize(bgr, big, cv::Size(c.width * scale, c.height * scale), 0, 0, cv::INTER_NEAREST);
  for (size_t k = 0; k < s.clicks().size(); ++k) {
    if (!s.clicks()[k]) continue;
    cv::Point p(static_cast<int>((s.clicks()[k]->x() + 0.5) * scale), static_cast<int>((s.clicks()[k]->y() + 0.5) * scale));
    cv::drawMarker(big, p, cv::Scalar(255, 0, 255), cv::MARKER_CROSS, 3 * scale, 2);
    cv::putText(big, s.keypoints()[k].name, p + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 0, 255), 1);
  }
  cv::rectangle(big, cv::Rect(0, 0, big.cols, 22), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(big, s.prompt(), cv::Point(4, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1);
  return big;
}
}  // namespace

std::optional<FirstFrameClicks> interactive_clicks(const Episode& ep, int cam, const std::string& title, int scale) {
  require_display();
  require(cam >= 0 && cam < static_cast<int>(ep.cameras.size()) && ep.num_steps() > 0 && !ep.rgb[cam].empty(),
          "nothing to click: the episode has no frames");
  require(scale >= 1 && scale <= 16, "window scale must be in 1..16");
  ClickSession session(ep.keypoints, ep.cameras[cam].width, ep.cameras[cam].height);
  MouseState mouse{&session, scale};
  cv::namedWindow(title, cv::WINDOW_AUTOSIZE);
  cv::setMouseCallback(title, on_mouse, &mouse);
  while (session.state() == ClickSession::State::kClicking) {
    if (mouse.dirty) {
      cv::imshow(title, draw(ep, cam, session, scale));
      mouse.dirty = false;
    }
    int key = cv::waitKey(30);
    if (key >= 0) {
      session.key(key);
      mouse.dirty = true;
    }
    // Closing the window is an abort, like q.
    if (cv::getWindowProperty(title, cv::WND_PROP_VISIBLE) < 1) session.key('q');
  }
  cv::destroyWindow(title);
  cv::waitKey(1);
  if (session.state() == ClickSession::State::kAborted) return std::nullopt;
  return session.clicks();
}

}  // namespace dpga::data
