#pragma once
// UR5e kinematics from the published standard DH parameters (Universal Robots), plus the link
// inertial data the ODE model uses. Frame i is the DH frame after joint i; frame 0 is the robot
// base (= world frame in the simulation), frame 6 the tool flange.
//
//   T_i = Rz(q_i) * Tz(d_i) * Tx(a_i) * Rx(alpha_i)
#include <array>
#include <vector>

#include <Eigen/Geometry>

namespace dpga::sim {

constexpr int kArmDof = 6;
using JointVector = Eigen::Matrix<double, kArmDof, 1>;

struct Ur5e {
  static constexpr std::array<double, kArmDof> d = {0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996};
  static constexpr std::array<double, kArmDof> a = {0.0, -0.425, -0.3922, 0.0, 0.0, 0.0};
  static constexpr std::array<double, kArmDof> alpha = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};
  static constexpr std::array<double, kArmDof> mass = {3.761, 8.058, 2.846, 1.37, 1.3, 0.365};  // kg
  // Centre of mass of link i in DH frame i [m] (UR's published dynamics data for the UR5e).
  static constexpr std::array<std::array<double, 3>, kArmDof> com = {{{0.0, -0.02561, 0.00193},
                                                                      {0.2125, 0.0, 0.11336},
                                                                      {0.15, 0.0, 0.0265},
                                                                      {0.0, -0.0018, 0.01634},
                                                                      {0.0, 0.0018, 0.01634},
                                                                      {0.0, 0.0, -0.001159}}};
  // Joint position limits [rad]: +-2pi except the elbow (+-pi, self-collision).
  static constexpr std::array<double, kArmDof> q_max = {2 * M_PI, 2 * M_PI, M_PI, 2 * M_PI, 2 * M_PI, 2 * M_PI};
  // Speed limits [rad/s]: the UR5e's 180 deg/s on every joint.
  static constexpr std::array<double, kArmDof> qd_max = {M_PI, M_PI, M_PI, M_PI, M_PI, M_PI};
  // Joint torque limits [Nm] (size 3 joints: 150, size 1 wrist joints: 28).
  static constexpr std::array<double, kArmDof> torque_max = {150, 150, 150, 28, 28, 28};
};

// DH transform of joint i at angle q.
Eigen::Isometry3d dh_transform(int i, double q);

// Pose of every DH frame 1..6 in the base frame (frames[i] = frame i+1).
std::array<Eigen::Isometry3d, kArmDof> forward_kinematics_frames(const JointVector& q);

// Pose of the tool flange (frame 6) in the base frame.
Eigen::Isometry3d forward_kinematics(const JointVector& q);

// All analytical inverse kinematics solutions (up to 8) for a flange pose, each joint wrapped
// to (-pi, pi]. Solutions whose FK misses the pose by more than 1e-6 m are dropped.
std::vector<JointVector> inverse_kinematics_all(const Eigen::Isometry3d& flange);

// The IK solution closest to `reference` (each joint shifted by multiples of 2pi towards the
// reference and kept within the joint limits). Returns false when the pose is unreachable.
bool inverse_kinematics(const Eigen::Isometry3d& flange, const JointVector& reference, JointVector& q_out);

// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

}  // namespace dpga::sim
