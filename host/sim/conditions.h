#pragma once
// Evaluation conditions (paper, "Evaluation Conditions") and the target-object positions.
//
//   demo         the two demonstrated positions (world_idx 0 = A, 1 = B), green table
//   id           10 positions interpolated between A and B, green table
//   pos-ood      10 unseen positions: 4 extrapolating beyond A/B along the demo axis, 6 shifted
//                perpendicular to it
//   app-ood      the id positions, table with random colourful square patches
//   pos-app-ood  the pos-ood positions with patches
// The demo axis is the world y axis (left-right in the front camera); the target object is the
// pole (ring), the pole pair (cable) or the source box (particle).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace dpga::sim {

enum class Condition { Demo, Id, PosOod, AppOod, PosAppOod };

// Parses "demo", "id", "pos-ood", "app-ood", "pos-app-ood"; throws dpga::Error otherwise.
Condition parse_condition(const std::string& name);
std::string condition_name(Condition c);
const std::vector<std::string>& condition_names();
bool has_patches(Condition c);
bool is_position_ood(Condition c);
int num_worlds(Condition c);  // 2 for demo, 10 otherwise

// Target-object position (x, y) on the table [m] for the task's condition and world_idx
// (throws dpga::Error when world_idx is outside [0, num_worlds)).
Eigen::Vector2d target_position(const std::string& task, Condition c, int world_idx);

// Seed of the table's patch pattern for an appearance-OOD world (depends on seed and world_idx).
uint64_t appearance_seed(uint64_t seed, int world_idx);

}  // namespace dpga::sim
