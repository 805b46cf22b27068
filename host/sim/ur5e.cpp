#include "sim/ur5e.h"

#include <cmath>
#include <limits>

namespace dpga::sim {

double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a - M_PI == -M_PI ? M_PI : a - M_PI;
}

Eigen::Isometry3d dh_transform(int i, double q) {
  const double ct = std::cos(q), st = std::sin(q);
  const double ca = std::cos(Ur5e::alpha[i]), sa = std::sin(Ur5e::alpha[i]);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() << ct, -st * ca, st * sa, Ur5e::a[i] * ct,
                st, ct * ca, -ct * sa, Ur5e::a[i] * st,
                0, sa, ca, Ur5e::d[i],
                0, 0, 0, 1;
  return T;
}

std::array<Eigen::Isometry3d, kArmDof> forward_kinematics_frames(const JointVector& q) {
  std::array<Eigen::Isometry3d, kArmDof> frames;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < kArmDof; ++i) {
    T = T * dh_transform(i, q[i]);
    frames[i] = T;
  }
  return frames;
}

Eigen::Isometry3d forward_kinematics(const JointVector& q) { return forward_kinematics_frames(q)[5]; }

namespace {
Eigen::Matrix3d rot_z(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rot_x(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
double clamp1(double x) { return x > 1 ? 1 : (x < -1 ? -1 : x); }
}  // namespace

// Derivation (frames as in the header): joints 2-4 are parallel, so in frame 1
//   R_16 = Rz(q2+q3+q4) Ry(-q5) Rz(q6),  z-row of R_16 = [s5 c6, -s5 s6, c5],
//   z of the flange origin in frame 1 = d4 + d6 c5, and the wrist-centre (frame 5 origin) lies
//   at height d4 in frame 1, which gives q1. q2, q3 follow from the planar 2-link a2, a3.
std::vector<JointVector> inverse_kinematics_all(const Eigen::Isometry3d& flange) {
  const double d1 = Ur5e::d[0], d4 = Ur5e::d[3], d5 = Ur5e::d[4], d6 = Ur5e::d[5];
  const double a2 = Ur5e::a[1], a3 = Ur5e::a[2];
  std::vector<JointVector> out;
  const Eigen::Vector3d p = flange.translation();
  const Eigen::Matrix3d R = flange.linear();
  const Eigen::Vector3d p05 = p - d6 * R.col(2);
  const double rxy = std::hypot(p05.x(), p05.y());
  if (rxy < std::abs(d4)) return out;
  const double psi = std::atan2(p05.y(), p05.x());
  const double phi = std::asin(d4 / rxy);
  const Eigen::Matrix3d Rx90 = rot_x(M_PI / 2);
  for (double q1 : {psi + phi, psi + M_PI - phi}) {
    const Eigen::Matrix3d R01 = rot_z(q1) * Rx90;
    const Eigen::Matrix3d R16 = R01.transpose() * R;
    const Eigen::Vector3d p16 = R01.transpose() * (p - Eigen::Vector3d(0, 0, d1));
    const double c5 = (p16.z() - d4) / d6;
    if (std::abs(c5) > 1 + 1e-9) continue;
    const double q5a = std::acos(clamp1(c5));
    for (double q5 : {q5a, -q5a}) {
      const double s5 = std::sin(q5);
      double q6 = 0;
      if (std::abs(s5) > 1e-9) q6 = std::atan2(-R16(2, 1) / s5, R16(2, 0) / s5);
      const Eigen::Matrix3d R234 = R16 * rot_z(-q6) * rot_y(q5);
      const double q234 = std::atan2(R234(1, 0), R234(0, 0));
      const Eigen::Matrix3d R14 = rot_z(q234) * Rx90;
      const Eigen::Vector3d p46(-s5 * d6, std::cos(q5) * d6, d5);
      const Eigen::Vector3d p14 = p16 - R14 * p46;
      const double x = p14.x(), y = p14.y();
      const double c3 = (x * x + y * y - a2 * a2 - a3 * a3) / (2 * a2 * a3);
      if (std::abs(c3) > 1 + 1e-9) continue;
      const double q3a = std::acos(clamp1(c3));
      for (double q3 : {q3a, -q3a}) {
        const double q2 = std::atan2(y, x) - std::atan2(a3 * std::sin(q3), a2 + a3 * std::cos(q3));
        const double q4 = q234 - q2 - q3;
        JointVector q;
        q << q1, q2, q3, q4, q5, q6;
        for (int i = 0; i < kArmDof; ++i) q[i] = wrap_angle(q[i]);
        const Eigen::Isometry3d T = forward_kinematics(q);
        if ((T.translation() - p).norm() > 1e-6 || (T.linear() - R).norm() > 1e-6) continue;
        out.push_back(q);
      }
    }
  }
  return out;
}

bool inverse_kinematics(const Eigen::Isometry3d& flange, const JointVector& reference, JointVector& q_out) {
  const std::vector<JointVector> sols = inverse_kinematics_all(flange);
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  for (JointVector q : sols) {
    bool ok = true;
    for (int i = 0; i < kArmDof; ++i) {
      // Shift by 2pi towards the reference (joints turn more than once), then check limits.
      q[i] = reference[i] + wrap_angle(q[i] - reference[i]);
      if (std::abs(q[i]) > Ur5e::q_max[i]) q[i] -= std::copysign(2 * M_PI, q[i]);
      if (std::abs(q[i]) > Ur5e::q_max[i]) ok = false;
    }
    if (!ok) continue;
    const double dist = (q - reference).squaredNorm();
    if (dist < best) {
      best = dist;
      q_out = q;
      found = true;
    }
  }
  return found;
}

}  // namespace dpga::sim
