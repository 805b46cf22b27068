#pragma once
// Pinhole camera shared by the renderer, the dataset and the tracker (header-only, Eigen only).
//
// Conventions (OpenCV's): camera frame x right, y down, z forward (optical axis); pixel
// coordinates are continuous with the centre of pixel (0,0) at (0,0), so u = fx*x/z + cx.
// `world_from_cam` maps camera-frame points to world-frame points (the extrinsics stored in
// the dataset are this matrix and its inverse).
#include <Eigen/Geometry>
#include <string>

namespace dpga::sim {

struct Camera {
  std::string name = "front";
  int width = 128, height = 96;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();

  Eigen::Matrix3d intrinsics() const {
    Eigen::Matrix3d K;
    K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return K;
  }
  Eigen::Isometry3d cam_from_world() const { return world_from_cam.inverse(); }

  // Projects a world point to pixels; returns false when it is behind the camera.
  bool project(const Eigen::Vector3d& p_world, Eigen::Vector2d& uv) const {
    Eigen::Vector3d p = cam_from_world() * p_world;
    if (p.z() <= 1e-9) return false;
    uv = Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
    return true;
  }
  bool inside(const Eigen::Vector2d& uv) const {
    return uv.x() >= 0 && uv.y() >= 0 && uv.x() <= width - 1 && uv.y() <= height - 1;
  }

  // A camera at `eye` looking at `target` with world "up" hint, vertical field of view in degrees.
  static Camera look_at(const std::string& name, int width, int height, double vfov_deg,
                        const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                        const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ()) {
    Camera c;
    c.name = name;
    c.width = width;
    c.height = height;
    c.fy = 0.5 * height / std::tan(0.5 * vfov_deg * M_PI / 180.0);
    c.fx = c.fy;
    c.cx = 0.5 * (width - 1);
    c.cy = 0.5 * (height - 1);
    Eigen::Vector3d z = (target - eye).normalized();
    Eigen::Vector3d x = z.cross(up).normalized();  // right
    Eigen::Vector3d y = z.cross(x);                // down
    Eigen::Matrix3d R;
    R.col(0) = x;
    R.col(1) = y;
    R.col(2) = z;
    c.world_from_cam.linear() = R;
    c.world_from_cam.translation() = eye;
    return c;
  }
};

}  // namespace dpga::sim
