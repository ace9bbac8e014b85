#include "asv/render/camera.hpp"

#include <cmath>

namespace asv::render {

std::optional<ViewMode> parse_view(const std::string& s) {
  if (s == "chase") return ViewMode::Chase;
  if (s == "side") return ViewMode::Side;
  if (s == "top") return ViewMode::Top;
  if (s == "free") return ViewMode::Free;
  return std::nullopt;
}

const char* to_string(ViewMode v) {
  switch (v) {
    case ViewMode::Chase:
      return "chase";
    case ViewMode::Side:
      return "side";
    case ViewMode::Top:
      return "top";
    case ViewMode::Free:
      return "free";
  }
  return "?";
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 f = (target - eye).normalized();
  const Vec3 s = f.cross(up).normalized();
  const Vec3 u = s.cross(f);
  Mat4 m = Mat4::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Mat4 perspective(double fovy_deg, double aspect, double zn, double zf) {
  const double f = 1.0 / std::tan(fovy_deg * M_PI / 360.0);
  Mat4 m = Mat4::Zero();
  m(0, 0) = f / aspect;
  m(1, 1) = f;
  m(2, 2) = (zf + zn) / (zn - zf);
  m(2, 3) = 2.0 * zf * zn / (zn - zf);
  m(3, 2) = -1.0;
  return m;
}

Mat4 Camera::view() const { return look_at(eye, target, up); }

Mat4 Camera::projection() const {
  Mat4 shift = Mat4::Identity();
  shift(0, 3) = shift_x;
  shift(1, 3) = shift_y;
  return shift * perspective(fovy_deg, double(width) / double(height), znear, zfar);
}

std::optional<Eigen::Vector2d> Camera::project(const Vec3& p) const {
  const Eigen::Vector4d c = view_projection() * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
  if (c.w() <= 1e-9) return std::nullopt;
  const double nx = c.x() / c.w(), ny = c.y() / c.w();
  return Eigen::Vector2d((nx + 1.0) * 0.5 * width, (1.0 - ny) * 0.5 * height);
}

Camera make_camera(ViewMode v, const Vec3& body, int w, int h, const FreeCamera& free) {
  Camera c;
  c.width = w;
  c.height = h;
  // the panels cover the left part of the image: move the subject right of the centre
  c.shift_x = 0.24;
  switch (v) {
    case ViewMode::Chase:
      // walk.c: eye (800, 800, 550) cm from the body point, looking at 50 cm below it; the x
      // offset is taken as "behind" (the listing's 800-tx is read as -800 relative).
      c.target = body + Vec3(0.0, 0.0, -0.5);
      c.eye = c.target + 0.75 * Vec3(-8.0, 8.0, 6.0);  // the thesis's direction, a little closer
      c.fovy_deg = 50.0;
      c.shift_y = -0.25;  // the vehicle a little below the centre: a band of sky above the board
      break;
    case ViewMode::Side:
      c.target = body + Vec3(0.0, 0.0, -0.6);
      c.eye = c.target + Vec3(0.0, -11.0, 1.2);  // from the right: forward is to the right
      c.fovy_deg = 40.0;
      break;
    case ViewMode::Top:
      c.target = Vec3(body.x(), body.y(), 0.0);
      c.eye = c.target + Vec3(0.0, 0.0, 15.0);
      c.up = Vec3::UnitY();
      c.fovy_deg = 40.0;
      break;
    case ViewMode::Free:
      c.eye = free.eye;
      c.target = free.target;
      c.fovy_deg = 45.0;
      break;
  }
  return c;
}

}  // namespace asv::render
