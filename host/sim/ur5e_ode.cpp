#include "sim/ur5e_ode.h"

#include <algorithm>
#include <cmath>

namespace dpga::sim {

namespace {
const Eigen::Vector3f kLinkColor(0.62f, 0.66f, 0.70f);
const Eigen::Vector3f kJointColor(0.22f, 0.42f, 0.72f);
const Eigen::Vector3f kGripperColor(0.15f, 0.15f, 0.17f);
const double kLinkRadius[kArmDof] = {0.060, 0.055, 0.045, 0.040, 0.040, 0.040};
constexpr double kServoGain = 25.0;      // 1/s: velocity per unit position error
constexpr double kServoIntegral = 150.0; // 1/s^2
constexpr double kIntegralLimit = 0.02;  // rad s

// Finger i (0: +x side of the flange, 1: -x side) centre in the flange frame at inward offset s.
Eigen::Isometry3d flange_from_finger(int i, double s) {
  const double side = i == 0 ? 1.0 : -1.0;
  const double x = side * (GripperSpec::max_gap / 2 + GripperSpec::finger_half[0] - s);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, 0, GripperSpec::finger_center_z);
  return T;
}

Eigen::Isometry3d cylinder_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = 0.5 * (a + b);
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), (b - a).normalized()).toRotationMatrix();
  return T;
}
}  // namespace

Eigen::Isometry3d Arm::flange_from_tcp() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, GripperSpec::tcp_z);
  return T;
}

Arm::Arm(World& world, const JointVector& q, double gripper) : world_(world) {
  // Build at q = 0 with the fingers fully open so every joint's zero is the DH zero, then move
  // the bodies to q (the joints keep their zero references).
  const auto frames0 = forward_kinematics_frames(JointVector::Zero());
  dBodyID parent = nullptr;
  Eigen::Vector3d prev_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_axis = Eigen::Vector3d::UnitZ();
  for (int i = 0; i < kArmDof; ++i) {
    Eigen::Isometry3d body_in_frame = Eigen::Isometry3d::Identity();
    body_in_frame.translation() = Eigen::Vector3d(Ur5e::com[i][0], Ur5e::com[i][1], Ur5e::com[i][2]);
    frame_from_body_[i] = body_in_frame;
    const Eigen::Isometry3d body_world = frames0[i] * body_in_frame;
    const double r = kLinkRadius[i];
    links_[i] = world.add_body(body_world, Ur5e::mass[i], Eigen::Vector3d(r, r, r));
    dBodySetGyroscopicMode(links_[i], 0);
    const Eigen::Vector3d origin = frames0[i].translation();
    if ((origin - prev_origin).norm() > 1e-6) {
      Visual v;
      v.body = links_[i];
      v.body_from_shape = body_world.inverse() * cylinder_between(prev_origin, origin);
      v.kind = Shape::Kind::Cylinder;
      v.size = Eigen::Vector3d(r * 0.8, 0.5 * (origin - prev_origin).norm(), 0);
      v.color = kLinkColor;
      world.add_visual(v);
    }
    {  // joint housing on the joint axis
      Visual v;
      v.body = links_[i];
      Eigen::Isometry3d H = Eigen::Isometry3d::Identity();
      H.translation() = prev_origin;
      H.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), prev_axis).toRotationMatrix();
      v.body_from_shape = body_world.inverse() * H;
      v.kind = Shape::Kind::Cylinder;
      v.size = Eigen::Vector3d(r, r, 0);
      v.color = kJointColor;
      world.add_visual(v);
    }
    dJointID h = dJointCreateHinge(world.world(), nullptr);
    dJointAttach(h, links_[i], parent);
    dJointSetHingeAnchor(h, prev_origin.x(), prev_origin.y(), prev_origin.z());
    dJointSetHingeAxis(h, prev_axis.x(), prev_axis.y(), prev_axis.z());
    dJointSetHingeParam(h, dParamFMax, Ur5e::torque_max[i]);
    dJointSetHingeParam(h, dParamVel, 0);
    hinges_[i] = h;
    parent = links_[i];
    prev_origin = origin;
    prev_axis = frames0[i].linear().col(2);
  }
  // Gripper: palm geometry on link 6, fingers on sliders along the flange x axis.
  const Eigen::Isometry3d flange0 = frames0[5];
  {
    dMass m, add;
    dBodyGetMass(links_[5], &m);
    dMassSetBoxTotal(&add, GripperSpec::palm_mass, 0.1, 0.04, 0.06);
    dMassAdd(&m, &add);  // kept centred: the palm sits on the flange axis
    m.c[0] = m.c[1] = m.c[2] = 0;
    dBodySetMass(links_[5], &m);
    Eigen::Isometry3d palm = flange0;
    palm.translation() += flange0.linear() * Eigen::Vector3d(0, 0, GripperSpec::palm_half[2]);
    GeomInfo info;
    info.group = 1;
    info.mu = GripperSpec::mu;
    world.add_box(links_[5], palm,
                  Eigen::Vector3d(GripperSpec::palm_half[0], GripperSpec::palm_half[1], GripperSpec::palm_half[2]),
                  kGripperColor, info);
  }
  for (int i = 0; i < 2; ++i) {
    const Eigen::Isometry3d fp = flange0 * flange_from_finger(i, 0.0);
    const Eigen::Vector3d half(GripperSpec::finger_half[0], GripperSpec::finger_half[1], GripperSpec::finger_half[2]);
    fingers_[i] = world.add_body(fp, GripperSpec::finger_mass, half);
    GeomInfo info;
    info.group = 1;
    info.mu = GripperSpec::mu;
    world.add_box(fingers_[i], fp, half, Eigen::Vector3f(0.85f, 0.45f, 0.10f), info);
    dJointID s = dJointCreateSlider(world.world(), nullptr);
    dJointAttach(s, fingers_[i], links_[5]);
    // Axis points inwards for each finger, so the slider position is the inward offset.
    const Eigen::Vector3d axis = flange0.linear().col(0) * (i == 0 ? -1.0 : 1.0);
    dJointSetSliderAxis(s, axis.x(), axis.y(), axis.z());
    dJointSetSliderParam(s, dParamLoStop, 0.0);
    dJointSetSliderParam(s, dParamHiStop, GripperSpec::max_gap / 2 - 0.001);
    dJointSetSliderParam(s, dParamFMax, GripperSpec::force);
    sliders_[i] = s;
  }
  // Move everything to the requested configuration.
  const auto frames = forward_kinematics_frames(q);
  for (int i = 0; i < kArmDof; ++i) set_body_pose(links_[i], frames[i] * frame_from_body_[i]);
  const double s = (1.0 - std::clamp(gripper, 0.0, 1.0)) * GripperSpec::max_gap / 2;
  for (int i = 0; i < 2; ++i) set_body_pose(fingers_[i], frames[5] * flange_from_finger(i, s));
  q_ = q;
  for (int i = 0; i < kArmDof; ++i) q_[i] = wrap_angle(q[i]);
  target_ = prev_target_ = q_;
  gripper_target_ = gripper;
  sense();
}

void Arm::add_flange_mass(double mass) {
  dMass m, add;
  dBodyGetMass(links_[5], &m);
  dMassSetSphereTotal(&add, mass, 0.03);
  dMassAdd(&m, &add);
  m.c[0] = m.c[1] = m.c[2] = 0;
  dBodySetMass(links_[5], &m);
}

Eigen::Isometry3d Arm::flange_pose() const { return body_pose(links_[5]) * frame_from_body_[5].inverse(); }

void Arm::set_target(const JointVector& q, double gripper, double control_dt) {
  prev_target_ = target_;
  target_ = q;
  for (int i = 0; i < kArmDof; ++i) target_[i] = std::clamp(target_[i], -Ur5e::q_max[i], Ur5e::q_max[i]);
  gripper_target_ = std::clamp(gripper, 0.0, 1.0);
  control_dt_ = control_dt;
}

void Arm::servo(double phase) {
  for (int i = 0; i < kArmDof; ++i) {
    const double setpoint = prev_target_[i] + phase * (target_[i] - prev_target_[i]);
    const double ff = (target_[i] - prev_target_[i]) / control_dt_;
    const double err = setpoint - q_[i];
    integral_[i] = std::clamp(integral_[i] + err * world_.dt(), -kIntegralLimit, kIntegralLimit);
    const double v = std::clamp(ff + kServoGain * err + kServoIntegral * integral_[i], -Ur5e::qd_max[i], Ur5e::qd_max[i]);
    dJointSetHingeParam(hinges_[i], dParamVel, v);
  }
  const double s_target = (1.0 - gripper_target_) * GripperSpec::max_gap / 2;
  for (int i = 0; i < 2; ++i) {
    const double v = std::clamp(20.0 * (s_target - finger_position(i)), -GripperSpec::speed, GripperSpec::speed);
    // Closing on an object keeps pushing with the full force limit.
    dJointSetSliderParam(sliders_[i], dParamVel, s_target > finger_position(i) + 1e-4 ? std::max(v, 0.02) : v);
  }
}

void Arm::sense() {
  for (int i = 0; i < kArmDof; ++i) {
    const double a = dJointGetHingeAngle(hinges_[i]);
    q_[i] += wrap_angle(a - q_[i]);
  }
}

JointVector Arm::qd() const {
  JointVector v;
  for (int i = 0; i < kArmDof; ++i) v[i] = dJointGetHingeAngleRate(hinges_[i]);
  return v;
}

double Arm::finger_position(int i) const { return dJointGetSliderPosition(sliders_[i]); }

double Arm::gripper() const {
  const double s = 0.5 * (finger_position(0) + finger_position(1));
  return std::clamp(1.0 - 2.0 * s / GripperSpec::max_gap, 0.0, 1.0);
}

double Arm::gripper_vel() const {
  const double r = 0.5 * (dJointGetSliderPositionRate(sliders_[0]) + dJointGetSliderPositionRate(sliders_[1]));
  return -2.0 * r / GripperSpec::max_gap;
}

}  // namespace dpga::sim
