#include "sim/conditions.h"

#include "sim/task.h"
#include "util/error.h"

namespace dpga::sim {

const std::vector<std::string>& condition_names() {
  static const std::vector<std::string> names = {"demo", "id", "pos-ood", "app-ood", "pos-app-ood"};
  return names;
}

Condition parse_condition(const std::string& name) {
  if (name == "demo") return Condition::Demo;
  if (name == "id") return Condition::Id;
  if (name == "pos-ood") return Condition::PosOod;
  if (name == "app-ood") return Condition::AppOod;
  if (name == "pos-app-ood") return Condition::PosAppOod;
  throw Error("unknown condition '" + name + "' (expected demo, id, pos-ood, app-ood or pos-app-ood)");
}

std::string condition_name(Condition c) { return condition_names()[static_cast<int>(c)]; }
bool has_patches(Condition c) { return c == Condition::AppOod || c == Condition::PosAppOod; }
bool is_position_ood(Condition c) { return c == Condition::PosOod || c == Condition::PosAppOod; }
int num_worlds(Condition c) { return c == Condition::Demo ? 2 : 10; }

namespace {
constexpr double kDemoHalfSpan = 0.10;   // demo positions at y = -0.10 and +0.10
constexpr double kPerpendicularShift = 0.07;
}  // namespace

Eigen::Vector2d target_position(const std::string& task, Condition c, int world_idx) {
  require(world_idx >= 0 && world_idx < num_worlds(c),
          "world_idx " + std::to_string(world_idx) + " out of range [0, " + std::to_string(num_worlds(c)) +
              ") for condition " + condition_name(c));
  const double x0 = task_spec(task).target_x;
  if (c == Condition::Demo) return {x0, world_idx == 0 ? -kDemoHalfSpan : kDemoHalfSpan};
  if (!is_position_ood(c)) {
    // Interpolated: centres of 10 equal bins between A and B (the demo positions themselves excluded).
    const double y = -kDemoHalfSpan + 2 * kDemoHalfSpan * (world_idx + 0.5) / 10.0;
    return {x0, y};
  }
  static const double extrapolated_y[4] = {-0.18, -0.14, 0.14, 0.18};
  if (world_idx < 4) return {x0, extrapolated_y[world_idx]};
  const int k = world_idx - 4;  // 0..5: x0 -+ shift at y = -0.06, 0, 0.06
  const double x = x0 + (k < 3 ? -kPerpendicularShift : kPerpendicularShift);
  const double y = -0.06 + 0.06 * (k % 3);
  return {x, y};
}

uint64_t appearance_seed(uint64_t seed, int world_idx) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(world_idx) * 0xD1B54A32D192ED03ull + 0x51ED;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace dpga::sim
