#pragma once
// The UR5e as an ODE articulated body: 6 links (masses from Ur5e), hinge joints on the DH axes
// driven by velocity motors acting as a joint-position servo (speed and torque limited, never
// teleported after reset), and a parallel two-finger gripper on the flange (two slider joints
// with force-limited motors; objects are held by contact friction only).
//
// Only the gripper (palm + fingers) and an attached tool have collision geometry; the arm links
// are visuals (the expert keeps them clear of the scene).
#include <array>

#include "sim/ur5e.h"
#include "sim/world.h"

namespace dpga::sim {

struct GripperSpec {
  static constexpr double max_gap = 0.085;       // finger opening at gripper = 1 [m]
  static constexpr double finger_half[3] = {0.006, 0.011, 0.025};
  static constexpr double finger_center_z = 0.085;  // along the flange z axis [m]
  static constexpr double palm_half[3] = {0.05, 0.02, 0.03};
  static constexpr double tcp_z = 0.105;         // tool centre point: 5 mm inside the fingertips
  static constexpr double finger_mass = 0.05;    // kg
  static constexpr double palm_mass = 0.4;       // kg (added to link 6)
  static constexpr double force = 15.0;          // closing force limit [N]
  static constexpr double speed = 0.15;          // finger speed limit [m/s]
  static constexpr double mu = 3.0;              // finger pad friction
};

class Arm {
 public:
  // Builds the arm in `world` at joint positions q (servo targets start there too) with the
  // gripper at opening `gripper` in [0,1].
  Arm(World& world, const JointVector& q, double gripper);

  // New absolute targets for the next control period (joints [rad], gripper opening [0,1]).
  void set_target(const JointVector& q, double gripper, double control_dt);
  // Motor commands for one physics substep; `phase` in (0,1] is the elapsed fraction of the
  // control period (the joint setpoint moves linearly from the previous target to the new one).
  void servo(double phase);
  // Reads the joint encoders after a physics step (angles are unwrapped across +-pi).
  void sense();

  const JointVector& q() const { return q_; }
  JointVector qd() const;
  double gripper() const;      // measured opening in [0,1]
  double gripper_vel() const;  // d(opening)/dt [1/s]

  dBodyID link(int i) const { return links_[i]; }
  dBodyID flange() const { return links_[5]; }
  dBodyID finger(int i) const { return fingers_[i]; }
  // DH frame 6 (the flange) from the link-6 body pose.
  Eigen::Isometry3d flange_pose() const;
  Eigen::Isometry3d tcp_pose() const { return flange_pose() * flange_from_tcp(); }
  static Eigen::Isometry3d flange_from_tcp();
  // Extra mass rigidly attached to the flange (a tool): added to link 6.
  void add_flange_mass(double mass);

 private:
  double finger_position(int i) const;  // inward displacement from fully open [m]

  World& world_;
  std::array<dBodyID, kArmDof> links_{};
  std::array<dJointID, kArmDof> hinges_{};
  std::array<Eigen::Isometry3d, kArmDof> frame_from_body_;  // DH frame i from body i
  std::array<dBodyID, 2> fingers_{};
  std::array<dJointID, 2> sliders_{};
  JointVector integral_ = JointVector::Zero();  // servo integral term (removes solver sag)
  JointVector q_ = JointVector::Zero(), target_ = JointVector::Zero(), prev_target_ = JointVector::Zero();
  double gripper_target_ = 1.0;
  double control_dt_ = 0.1;
};

}  // namespace dpga::sim
