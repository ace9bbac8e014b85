// Camera model of the display: view and projection matrices (OpenGL conventions, column vectors,
// earth frame z up, metres) and the projection of earth points to image pixels.
// Chase view: the thesis's (walk.c L1185, lookat(800-tx, 800+ty, 550, tx, ty, -50) in cm): the eye
// stays at a fixed offset from the body centre (behind, to the left and above), looking at a point
// 0.5 m below the body centre; it follows the body's translation, not its yaw.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>

namespace asv::render {

using Vec3 = Eigen::Vector3d;
using Mat4 = Eigen::Matrix4d;

enum class ViewMode { Chase, Side, Top, Free };

std::optional<ViewMode> parse_view(const std::string& s);  // "chase", "side", "top", "free"
const char* to_string(ViewMode v);

struct FreeCamera {  // --view free: a camera fixed in the earth frame
  Vec3 eye = Vec3(-7.0, 9.0, 5.5);
  Vec3 target = Vec3(4.0, 0.0, 0.8);
};

struct Camera {
  int width = 0, height = 0;
  Vec3 eye = Vec3::Zero(), target = Vec3::Zero(), up = Vec3::UnitZ();
  double fovy_deg = 45.0, znear = 0.5, zfar = 400.0;
  double shift_x = 0.0;  // horizontal lens shift in NDC (moves the target right of centre)
  double shift_y = 0.0;  // vertical lens shift in NDC
  Mat4 view() const;
  Mat4 projection() const;
  Mat4 view_projection() const { return projection() * view(); }
  // Pixel of an earth point: x to the right from the left edge, y down from the top edge, both at
  // pixel centres = integer + 0.5; nullopt when the point is behind the eye.
  std::optional<Eigen::Vector2d> project(const Vec3& p) const;
};

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up);
Mat4 perspective(double fovy_deg, double aspect, double znear, double zfar);

// The camera of a view for a body at `body` (earth frame centre) in an image of w x h pixels.
Camera make_camera(ViewMode v, const Vec3& body, int w, int h, const FreeCamera& free = {});

}  // namespace asv::render
