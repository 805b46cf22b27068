#include "data/episode.h"

#include <cmath>
#include <limits>
#include <set>

#include "util/error.h"

namespace dpga::data {

namespace {
void require_shape(const RowMatrixXd& m, int rows, int cols, const std::string& name) {
  require(m.rows() == rows && m.cols() == cols,
          "episode field '" + name + "' is " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
              ", expected " + std::to_string(rows) + "x" + std::to_string(cols));
}
}  // namespace

void validate_episode(const Episode& ep) {
  const int T = ep.num_steps();
  const int K = ep.num_keypoints();
  const int C = static_cast<int>(ep.cameras.size());
  require(T >= 1, "episode has no steps (time is empty)");
  require(!ep.task.empty(), "episode has no task name");
  require_shape(ep.joint_pos, T, kStateDim, "joint_pos");
  require_shape(ep.joint_vel, T, kStateDim, "joint_vel");
  require_shape(ep.actions, T, kActionDim, "actions");
  require_shape(ep.keypoints_world, T, 3 * K, "keypoints_world");
  require(static_cast<int>(ep.rgb.size()) == C,
          "episode has " + std::to_string(C) + " cameras but " + std::to_string(ep.rgb.size()) + " image streams");
  std::set<std::string> names;
  for (int c = 0; c < C; ++c) {
    const sim::Camera& cam = ep.cameras[c];
    require(!cam.name.empty() && cam.name.find('/') == std::string::npos && cam.name.find('.') == std::string::npos,
            "camera name '" + cam.name + "' is not usable as an HDF5 key");
    require(names.insert(cam.name).second, "camera name '" + cam.name + "' appears twice");
    require(cam.width > 0 && cam.height > 0, "camera '" + cam.name + "' has no image size");
    const size_t want = static_cast<size_t>(T) * cam.width * cam.height * 3;
    require(ep.rgb[c].size() == want, "camera '" + cam.name + "' has " + std::to_string(ep.rgb[c].size()) +
                                          " image bytes, expected T*H*W*3 = " + std::to_string(want));
  }
  for (const KeypointInfo& kp : ep.keypoints) require(!kp.name.empty(), "a keypoint has no name");
  require(ep.camera_keypoints.empty() || static_cast<int>(ep.camera_keypoints.size()) == C,
          "episode has " + std::to_string(C) + " cameras but " + std::to_string(ep.camera_keypoints.size()) +
              " keypoint channels");
  for (size_t c = 0; c < ep.camera_keypoints.size(); ++c) {
    const CameraKeypoints& ck = ep.camera_keypoints[c];
    const std::string cam = ep.cameras[c].name;
    require_shape(ck.truth, T, 2 * K, cam + " keypoint truth");
    if (ck.has_annotation()) {
      require_shape(ck.annotated, T, 2 * K, cam + " annotated keypoints");
      require(ck.status.size() == static_cast<size_t>(T) * K,
              cam + " keypoint status has " + std::to_string(ck.status.size()) + " entries, expected T*K");
      for (uint8_t s : ck.status)
        require(s <= uint8_t(KeypointStatus::kReacquired), cam + " keypoint status " + std::to_string(s) + " is unknown");
    }
  }
}

void fill_projected_truth(Episode& ep) {
  const int T = ep.num_steps();
  const int K = ep.num_keypoints();
  ep.camera_keypoints.resize(ep.cameras.size());
  for (size_t c = 0; c < ep.cameras.size(); ++c) {
    CameraKeypoints& ck = ep.camera_keypoints[c];
    ck.truth.resize(T, 2 * K);
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < K; ++k) {
        Eigen::Vector3d p(ep.keypoints_world(t, 3 * k), ep.keypoints_world(t, 3 * k + 1), ep.keypoints_world(t, 3 * k + 2));
        Eigen::Vector2d uv;
        if (!ep.cameras[c].project(p, uv)) uv.setConstant(std::numeric_limits<double>::quiet_NaN());
        ck.truth(t, 2 * k) = uv.x();
        ck.truth(t, 2 * k + 1) = uv.y();
      }
  }
}

}  // namespace dpga::data
