// Chains of capsules: bending friction holds a cantilever when it exceeds the gravity moment
// and lets it hang otherwise; a closed ring keeps its loop.
#include <gtest/gtest.h>

#include "sim/task.h"

using namespace dpga::sim;

namespace {
// A straight horizontal chain of n segments along +x at z = 0.3 with its first segment welded
// to the world; returns the tip height after 1 s.
double cantilever_tip_drop(double stiffness, int n) {
  World w;
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j <= n; ++j) pts.emplace_back(0.03 * j, 0, 0.3);
  ChainOptions opt;
  opt.bend_stiffness = stiffness;
  opt.armature = 4e-6;
  opt.bend_damping = 4e-4;
  Chain c;
  c.build(w, pts, opt, 2);
  dJointID fix = dJointCreateFixed(w.world(), nullptr);
  dJointAttach(fix, c.body(0), nullptr);
  dJointSetFixed(fix);
  double max_speed = 0;
  for (int s = 0; s < 1000; ++s) {
    c.apply_springs();
    w.step();
    for (int j = 0; j < n; ++j) max_speed = std::max(max_speed, to_eigen(dBodyGetLinearVel(c.body(j))).norm());
  }
  EXPECT_LT(max_speed, 2.0);  // no blow-up
  return 0.3 - c.segment_end(n - 1).z();
}
}  // namespace

TEST(Chain, StiffnessHoldsACantilever) {
  // 5 segments of 5 g, 3 cm: moment at the first joint ~ 0.02 kg * 9.81 * 0.06 m = 0.012 N m,
  // so k = 0.25 N m/rad bends it by a few degrees, k = 0.002 lets it hang.
  EXPECT_LT(cantilever_tip_drop(0.25, 5), 0.015);
  EXPECT_GT(cantilever_tip_drop(0.002, 5), 0.08);
}
