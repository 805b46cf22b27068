#include <gtest/gtest.h>

#include "policy/training_data.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;

namespace {
PolicyConfig tiny_config() {
  PolicyConfig c = PolicyConfig::load("models/configs/m7.json");
  c.image_width = 16;
  c.image_height = 16;
  c.backbone.stage_widths = {8};  // stride 4
  return c;
}

data::Episode make_episode(int T, double offset, bool annotate) {
  data::Episode ep;
  ep.task = "ring";
  sim::Camera cam;
  cam.width = cam.height = 16;
  ep.cameras = {cam};
  ep.keypoints = {{"dyn", true}, {"stat", false}};
  ep.time.resize(T);
  ep.joint_pos.resize(T, 7);
  ep.actions.resize(T, 7);
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < 7; ++i) {
      ep.joint_pos(t, i) = offset + t + 0.1 * i;
      ep.actions(t, i) = offset + t + 1 + 0.1 * i;
    }
  ep.rgb = {std::vector<uint8_t>(static_cast<size_t>(T) * 16 * 16 * 3)};
  for (int t = 0; t < T; ++t) ep.rgb[0][static_cast<size_t>(t) * 16 * 16 * 3] = static_cast<uint8_t>(10 * t);
  data::CameraKeypoints ck;
  if (annotate) {
    ck.annotated = data::RowMatrixXd::Zero(T, 4);
    ck.status.assign(static_cast<size_t>(T) * 2, uint8_t(data::KeypointStatus::kTracked));
    for (int t = 0; t < T; ++t) {
      ck.annotated(t, 0) = 15.0;  // right edge -> +1
      ck.annotated(t, 1) = 0.0;   // top edge -> -1
    }
    ck.status[2 * (T - 1) + 1] = uint8_t(data::KeypointStatus::kLost);
  }
  ep.camera_keypoints = {ck};
  return ep;
}
}  // namespace

TEST(TrainingData, WindowsPaddingAndNormalisation) {
  std::vector<data::Episode> eps = {make_episode(10, 0, true), make_episode(12, 5, true)};
  TrainingData td(eps, tiny_config(), true);
  // Every frame is a current observation as long as the chunk overhangs by < action_execute.
  // Ta=16, To=2: t + 15 <= T + 7  ->  t <= T - 8.
  EXPECT_EQ(td.num_samples(), (10 - 8 + 1) + (12 - 8 + 1));
  Batch b;
  int ids[2] = {0, td.num_samples() - 1};
  td.fill(ids, 2, b);
  ASSERT_EQ(b.images.size(), 2u * 2 * 1 * 3 * 16 * 16);
  // Sample 0: current t = 0, so obs step 0 is padded with frame 0 as well.
  EXPECT_FLOAT_EQ(b.images[0], -1.f);  // (0 - 128) / 128
  EXPECT_FLOAT_EQ(b.images[3 * 256], -1.f);
  // State dim 0 spans [0, 16] over both episodes -> t=0 of episode 0 maps to -1.
  EXPECT_FLOAT_EQ(b.state[0], -1.f);
  // Keypoints in unit coordinates; the lost one is masked.
  EXPECT_FLOAT_EQ(b.keypoints[0], 1.f);
  EXPECT_FLOAT_EQ(b.keypoints[1], -1.f);
  EXPECT_FLOAT_EQ(b.kp_valid[0], 1.f);
  // The last sample of episode 1 runs past the end: its last actions repeat the final action.
  const int Da = 7, Ta = 16;
  EXPECT_FLOAT_EQ(b.actions[(1 * Ta + Ta - 1) * Da], b.actions[(1 * Ta + Ta - 2) * Da]);
  EXPECT_FLOAT_EQ(b.actions[(1 * Ta + Ta - 1) * Da], 1.f);  // max action of dim 0
  EXPECT_NE(td.data_hash(), 0u);
}

TEST(TrainingData, KeypointVariantNeedsAnnotation) {
  std::vector<data::Episode> eps = {make_episode(10, 0, false)};
  try {
    TrainingData td(eps, tiny_config(), true);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no keypoint annotation"), std::string::npos);
  }
  EXPECT_NO_THROW(TrainingData(eps, tiny_config(), false));
}

TEST(TrainingData, ImageSizeMismatchIsAnError) {
  std::vector<data::Episode> eps = {make_episode(10, 0, true)};
  PolicyConfig c = tiny_config();
  c.image_width = 32;
  EXPECT_THROW(TrainingData(eps, c, true), Error);
}

TEST(Normalizer, RoundTrip) {
  data::RowMatrixXd m(2, 2);
  m << -1, 3, 5, 3;
  Normalizer n = Normalizer::fit({&m});
  EXPECT_FLOAT_EQ(n.normalize(0, -1), -1.f);
  EXPECT_FLOAT_EQ(n.normalize(0, 5), 1.f);
  EXPECT_NEAR(n.unnormalize(0, n.normalize(0, 2.2)), 2.2, 1e-6);
  EXPECT_FLOAT_EQ(n.normalize(1, 3), 0.f);  // constant dimension
  EXPECT_DOUBLE_EQ(n.unnormalize(1, 0.7f), 3.0);
}
