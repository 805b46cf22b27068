// Oracle click noise statistics and determinism, the interactive click session's key logic,
// and the missing-display error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "data/annotate.h"
#include "synthetic_episode.h"
#include "util/error.h"

using namespace dpga::data;

namespace {
Episode small_episode(int steps = 3) {
  synth::SyntheticOptions o;
  o.steps = steps;
  o.width = 64;
  o.height = 48;
  o.path = [](int) { return Eigen::Vector2d(30.25, 20.75); };
  o.static_point = Eigen::Vector2d(50.5, 10.125);
  o.radius = 6;
  return synth::make_synthetic_episode(o);
}
}  // namespace

TEST(OracleClicks, NoiseFreeClicksAreTheProjectedTruth) {
  Episode ep = small_episode();
  FirstFrameClicks c = oracle_clicks(ep, 0, {0.0, 1});
  ASSERT_EQ(c.size(), 2u);
  ASSERT_TRUE(c[0] && c[1]);
  EXPECT_NEAR(c[0]->x(), 30.25, 1e-9);
  EXPECT_NEAR(c[0]->y(), 20.75, 1e-9);
  EXPECT_NEAR(c[1]->x(), 50.5, 1e-9);
  EXPECT_NEAR(c[1]->y(), 10.125, 1e-9);
}

TEST(OracleClicks, NoiseIsGaussianWithTheGivenSigma) {
  // Over many episodes the click offsets have mean ~0, per-axis sigma ~PX, uncorrelated axes and
  // a Gaussian radius distribution (Rayleigh: median = sigma * sqrt(2 ln 2)).
  Episode ep = small_episode(1);
  const double sigma = 1.5;
  const int n = 4000;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  std::vector<double> radii;
  for (int i = 0; i < n; ++i) {
    ep.episode_index = i;
    FirstFrameClicks c = oracle_clicks(ep, 0, {sigma, 42});
    const double dx = c[0]->x() - 30.25, dy = c[0]->y() - 20.75;
    sx += dx, sy += dy, sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
    radii.push_back(std::hypot(dx, dy));
  }
  const double mx = sx / n, my = sy / n;
  const double vx = sxx / n - mx * mx, vy = syy / n - my * my, cxy = sxy / n - mx * my;
  const double se = sigma / std::sqrt(double(n));  // standard error of the mean
  EXPECT_LT(std::abs(mx), 4 * se);
  EXPECT_LT(std::abs(my), 4 * se);
  EXPECT_NEAR(std::sqrt(vx), sigma, 0.05 * sigma);
  EXPECT_NEAR(std::sqrt(vy), sigma, 0.05 * sigma);
  EXPECT_LT(std::abs(cxy) / (sigma * sigma), 0.07);
  std::nth_element(radii.begin(), radii.begin() + n / 2, radii.end());
  EXPECT_NEAR(radii[n / 2], sigma * std::sqrt(2 * std::log(2.0)), 0.06 * sigma);
}

TEST(OracleClicks, DeterministicPerSeedAndIndependentOfOrder) {
  Episode ep = small_episode(1);
  FirstFrameClicks a = oracle_clicks(ep, 0, {2.0, 7});
  FirstFrameClicks b = oracle_clicks(ep, 0, {2.0, 7});
  EXPECT_EQ(*a[0], *b[0]);
  EXPECT_EQ(*a[1], *b[1]);
  EXPECT_NE(*a[0], *a[1] - Eigen::Vector2d(50.5 - 30.25, 10.125 - 20.75)) << "keypoints get independent noise";
  FirstFrameClicks other_seed = oracle_clicks(ep, 0, {2.0, 8});
  EXPECT_NE(*a[0], *other_seed[0]);
  ep.episode_index++;
  EXPECT_NE(*a[0], *oracle_clicks(ep, 0, {2.0, 7})[0]) << "episodes get independent noise";
}

TEST(OracleClicks, InvisibleKeypointCannotBeClickedAndNoisyClicksAreClamped) {
  Episode ep = small_episode(1);
  // Static keypoint moved outside the image on frame 0.
  ep.camera_keypoints[0].truth(0, 2) = -3.0;
  FirstFrameClicks c = oracle_clicks(ep, 0, {0.0, 1});
  EXPECT_FALSE(c[1].has_value());
  ep.camera_keypoints[0].truth(0, 2) = 0.2;  // at the edge: big noise must still land inside
  for (int i = 0; i < 50; ++i) {
    ep.episode_index = i;
    c = oracle_clicks(ep, 0, {5.0, 3});
    ASSERT_TRUE(c[1]);
    EXPECT_TRUE(ep.cameras[0].inside(*c[1]));
  }
  EXPECT_THROW(oracle_clicks(ep, 0, {-1.0, 0}), dpga::Error);
  EXPECT_THROW(oracle_clicks(ep, 3, {1.0, 0}), dpga::Error);
}

TEST(OracleClicks, WorksFromWorldKeypointsWhenNoTruthChannelExists) {
  Episode ep = small_episode(1);
  ep.camera_keypoints.clear();
  FirstFrameClicks c = oracle_clicks(ep, 0, {0.0, 1});
  ASSERT_TRUE(c[0]);
  EXPECT_NEAR(c[0]->x(), 30.25, 1e-9);
}

TEST(ClickSession, ClickUndoSkipAccept) {
  std::vector<KeypointInfo> kps = {{"ring_low", true}, {"pole_base", false}};
  ClickSession s(kps, 128, 96);
  EXPECT_EQ(s.current(), 0);
  EXPECT_NE(s.prompt().find("ring_low"), std::string::npos);
  s.click(10.4, 20.6);
  EXPECT_EQ(s.current(), 1);
  EXPECT_NE(s.prompt().find("pole_base"), std::string::npos);
  s.key('u');  // undo the first click
  EXPECT_EQ(s.current(), 0);
  EXPECT_FALSE(s.clicks()[0]);
  s.key('s');  // skip ring_low
  EXPECT_EQ(s.current(), 1);
  s.click(500, -4);  // clamped into the image
  EXPECT_EQ(s.current(), 2);
  EXPECT_EQ(*s.clicks()[1], Eigen::Vector2d(127, 0));
  s.click(1, 1);  // all placed: further clicks are ignored
  EXPECT_EQ(*s.clicks()[1], Eigen::Vector2d(127, 0));
  EXPECT_EQ(s.state(), ClickSession::State::kClicking);
  s.key('\r');
  EXPECT_EQ(s.state(), ClickSession::State::kAccepted);
  EXPECT_FALSE(s.clicks()[0]);
  s.key('q');  // after accepting, keys do nothing
  EXPECT_EQ(s.state(), ClickSession::State::kAccepted);
}

TEST(ClickSession, AcceptEarlySkipsTheRestAndQuitAborts) {
  std::vector<KeypointInfo> kps = {{"a", true}, {"b", false}};
  ClickSession s(kps, 64, 48);
  s.click(3, 4);
  s.key('n');
  EXPECT_EQ(s.state(), ClickSession::State::kAccepted);
  EXPECT_TRUE(s.clicks()[0]);
  EXPECT_FALSE(s.clicks()[1]);
  ClickSession q(kps, 64, 48);
  q.key('u');  // undo with nothing to undo is harmless
  EXPECT_EQ(q.current(), 0);
  q.key(27);  // Esc
  EXPECT_EQ(q.state(), ClickSession::State::kAborted);
}

TEST(Interactive, MissingDisplayIsOneClearError) {
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  Episode ep = small_episode(1);
  try {
    interactive_clicks(ep, 0, "test");
    FAIL() << "expected an error without a display";
  } catch (const dpga::Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "--interactive needs a display ($DISPLAY is not set); use --oracle on a headless machine");
  }
}
