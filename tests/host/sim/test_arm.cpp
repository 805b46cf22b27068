// The ODE arm: encoders read the DH joint angles, the servo tracks targets under gravity within
// the speed limit, the gripper opens and closes, and the flange body matches FK.
#include <gtest/gtest.h>

#include "sim/ur5e_ode.h"

using namespace dpga::sim;

namespace {
JointVector home() {
  JointVector q;
  q << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;
  return q;
}
}  // namespace

TEST(Arm, EncodersReadTheBuildConfiguration) {
  World w;
  JointVector q;
  q << 0.3, -1.2, 1.4, -2.0, -1.4, 2.5;
  Arm arm(w, q, 1.0);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(arm.q()[i], q[i], 1e-9) << i;
  const Eigen::Isometry3d T = forward_kinematics(q);
  EXPECT_LT((arm.flange_pose().translation() - T.translation()).norm(), 1e-9);
  EXPECT_NEAR(arm.gripper(), 1.0, 1e-9);
}

TEST(Arm, ServoHoldsAndTracksUnderGravity) {
  World w;
  Arm arm(w, home(), 1.0);
  JointVector target = home();
  target[0] += 0.4;
  target[1] += 0.3;
  target[3] -= 0.5;
  // 2 s of 10 Hz control steps towards the target, in 0.05 rad increments per step at most.
  JointVector cmd = home();
  const int substeps = static_cast<int>(std::lround(0.1 / w.dt()));
  for (int k = 0; k < 20; ++k) {
    for (int i = 0; i < 6; ++i) cmd[i] += std::clamp(target[i] - cmd[i], -0.05, 0.05);
    arm.set_target(cmd, 0.0, 0.1);
    for (int s = 1; s <= substeps; ++s) {
      arm.servo(double(s) / substeps);
      w.step();
      arm.sense();
    }
  }
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(arm.q()[i], target[i], 3e-3) << i;
  EXPECT_LT(arm.gripper(), 0.05);  // closed on nothing
  // The encoder angles and the flange body agree with FK.
  EXPECT_LT((arm.flange_pose().translation() - forward_kinematics(arm.q()).translation()).norm(), 2e-3);
}

TEST(Arm, SpeedLimitBoundsTheMotion) {
  World w;
  Arm arm(w, home(), 1.0);
  JointVector target = home();
  target[0] += 2.0;  // a jump: the servo must take >= 2/pi s
  arm.set_target(target, 1.0, 0.1);
  const int substeps = static_cast<int>(std::lround(0.1 / w.dt()));
  double max_speed = 0;
  for (int s = 1; s <= 2 * substeps; ++s) {
    arm.servo(std::min(1.0, double(s) / substeps));
    w.step();
    arm.sense();
    max_speed = std::max(max_speed, std::abs(arm.qd()[0]));
  }
  EXPECT_LT(max_speed, M_PI * 1.06);  // the iterative solver overshoots the motor velocity slightly
  EXPECT_LT(arm.q()[0] - home()[0], M_PI * 0.2 + 0.01);
  EXPECT_GT(arm.q()[0] - home()[0], 0.3);
}
