#pragma once
// One demonstration (or rollout) in memory: what `dpga record` produces, what the HDF5 dataset
// stores per episode (docs/dataset.md) and what `dpga annotate` and the trainer read.
//
// Shapes: T = number of control steps (10 Hz), K = keypoints per camera (2: dynamic, static),
// C = cameras, H x W = image size. Matrices are row-major so they map 1:1 onto HDF5 datasets.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sim/camera.h"

namespace dpga::data {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kStateDim = 7;   // 6 UR5e joints [rad] + gripper opening in [0,1]
constexpr int kActionDim = 7;  // absolute targets, same layout as the state

struct KeypointInfo {
  std::string name;  // e.g. "ring_low", "pole_base"
  bool dynamic = false;  // dynamic keypoints are tracked; static ones stay at their first-frame position
};

// Status of an annotated / tracked keypoint in one frame.
enum class KeypointStatus : uint8_t {
  kMissing = 0,    // not annotated (skipped) or no annotation run yet
  kClicked = 1,    // set by a click (oracle or interactive) on the first frame
  kTracked = 2,    // propagated by the LK tracker, forward-backward check passed
  kStatic = 3,     // static keypoint held at its first-frame position
  kLost = 4,       // tracker lost it (forward-backward, eigenvalue, border or NCC check), until re-acquired
  kReacquired = 5, // tracked again after a loss: found by the frame-0 template search, then propagated
};

// Per camera keypoint channels.
struct CameraKeypoints {
  RowMatrixXd truth;               // T x 2K  projection of the 3D truth [px]
  RowMatrixXd annotated;           // T x 2K  clicked + tracked positions [px] (0 when missing)
  std::vector<uint8_t> status;     // T*K     KeypointStatus per frame and keypoint
  bool has_annotation() const { return !status.empty(); }
  bool valid(int t, int k, int K) const {
    uint8_t s = status[static_cast<size_t>(t) * K + k];
    return s == uint8_t(KeypointStatus::kClicked) || s == uint8_t(KeypointStatus::kTracked) ||
           s == uint8_t(KeypointStatus::kStatic) || s == uint8_t(KeypointStatus::kReacquired);
  }
};

struct Episode {
  // Attributes.
  std::string task;        // "ring", "cable", "particle"
  std::string condition;   // "id", "pos-ood", "app-ood", "pos-app-ood"
  int world_idx = 0;       // index of the target position / appearance draw within the condition
  double target_x = NAN, target_y = NAN;  // the target object's actual position [m] (NaN: not recorded)
  double grasp_offset_deg = NAN;           // the Ring expert's grasp turn (--grasp-jitter; NaN: none)
  uint64_t seed = 0;       // expert variation + appearance seed
  int episode_index = 0;
  bool success = false;    // physical success check at the end
  double control_dt = 0.1;  // s (10 Hz)

  std::vector<sim::Camera> cameras;     // C
  std::vector<KeypointInfo> keypoints;  // K (the same keypoints in every camera)

  std::vector<double> time;   // T        [s]
  RowMatrixXd joint_pos;      // T x 7    measured state (6 joints [rad], gripper [0,1])
  RowMatrixXd joint_vel;      // T x 7    measured velocities [rad/s, 1/s]
  RowMatrixXd actions;        // T x 7    commanded absolute targets issued at step t
  RowMatrixXd keypoints_world;             // T x 3K  3D truth [m], world frame
  std::vector<std::vector<uint8_t>> rgb;   // C x (T*H*W*3) uint8
  std::vector<CameraKeypoints> camera_keypoints;  // C
  // How the annotation channels were made (JSON: mode, click noise, seed, tracker parameters),
  // written by `dpga annotate`; empty when not annotated.
  std::string annotation_provenance;

  int num_steps() const { return static_cast<int>(time.size()); }
  int num_keypoints() const { return static_cast<int>(keypoints.size()); }
  // Pointer to frame t of camera c (H*W*3 bytes).
  const uint8_t* frame(int c, int t) const {
    const sim::Camera& cam = cameras[c];
    return rgb[c].data() + static_cast<size_t>(t) * cam.width * cam.height * 3;
  }
};

// Checks that every channel of the episode has the shapes documented above (throws dpga::Error
// naming the first inconsistent field). Called by DatasetWriter::append.
void validate_episode(const Episode& ep);

// Fills camera_keypoints[c].truth (T x 2K) by projecting keypoints_world through each camera;
// points behind a camera get NaN. Keeps the annotation channels as they are.
void fill_projected_truth(Episode& ep);

}  // namespace dpga::data
