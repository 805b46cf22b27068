// UR5e kinematics: FK against an independent product of elementary DH transforms, IK round trip.
#include <gtest/gtest.h>

#include <random>

#include "sim/ur5e.h"

using namespace dpga::sim;

namespace {
// Independent reference: Rz(q) Tz(d) Tx(a) Rx(alpha) composed from Eigen primitives, with the
// DH table typed in again here (not read from Ur5e) so a typo in either place shows up.
Eigen::Isometry3d reference_fk(const JointVector& q) {
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double al[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    T = T * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, d[i]) *
        Eigen::Translation3d(a[i], 0, 0) * Eigen::AngleAxisd(al[i], Eigen::Vector3d::UnitX());
  }
  return T;
}

double rotation_error(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}
}  // namespace

TEST(Ur5e, ForwardKinematicsMatchesDhProduct) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int n = 0; n < 1000; ++n) {
    JointVector q;
    for (int i = 0; i < 6; ++i) q[i] = 2 * u(rng);
    const Eigen::Isometry3d A = forward_kinematics(q), B = reference_fk(q);
    EXPECT_LT((A.translation() - B.translation()).norm(), 1e-6);
    EXPECT_LT(rotation_error(A.linear(), B.linear()), 1e-6);
  }
}

TEST(Ur5e, ZeroPoseIsTheKnownStretchedArm) {
  // At q = 0 the UR arm points along -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  const Eigen::Isometry3d T = forward_kinematics(JointVector::Zero());
  EXPECT_NEAR(T.translation().x(), -0.8172, 1e-9);
  EXPECT_NEAR(T.translation().y(), -0.2329, 1e-9);
  EXPECT_NEAR(T.translation().z(), 0.0628, 1e-9);
}

TEST(Ur5e, InverseKinematicsRoundTrip) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  int tested = 0;
  for (int n = 0; n < 1000; ++n) {
    JointVector q;
    for (int i = 0; i < 6; ++i) q[i] = u(rng);
    const Eigen::Isometry3d T = forward_kinematics(q);
    const std::vector<JointVector> all = inverse_kinematics_all(T);
    if (std::abs(std::sin(q[4])) < 1e-3) continue;  // wrist singularity: q6 is not determined
    ++tested;
    ASSERT_FALSE(all.empty());
    for (const JointVector& s : all) {
      const Eigen::Isometry3d Ts = forward_kinematics(s);
      EXPECT_LT((Ts.translation() - T.translation()).norm(), 1e-4);
      EXPECT_LT(rotation_error(Ts.linear(), T.linear()), 1e-4);
    }
    // The closest solution to the generating joints is the generating joints.
    JointVector best;
    ASSERT_TRUE(inverse_kinematics(T, q, best));
    EXPECT_LT((best - q).norm(), 1e-6);
  }
  EXPECT_GT(tested, 900);
}

TEST(Ur5e, InverseKinematicsRejectsUnreachablePose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1.5, 0.0, 0.3);
  JointVector q;
  EXPECT_FALSE(inverse_kinematics(T, JointVector::Zero(), q));
}

TEST(Ur5e, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 1e-12);
}
