// The renderer (display/): camera model, frame schedule, PNG round trip, and rendering a known pose:
// each foot, projected with the camera model, lands on a pixel of its foot colour.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unistd.h>

#include "asv/leg_kinematics.hpp"
#include "asv/render/image_io.hpp"
#include "asv/render/renderer.hpp"
#include "asv/working_volume.hpp"

using namespace asv;
using namespace asv::render;

TEST(Camera, ProjectsTheTargetToTheShiftedCentre) {
  Camera c = make_camera(ViewMode::Chase, Vec3(3, 1, 1.6), 1280, 720);
  const auto p = c.project(c.target);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 640 * (1 + c.shift_x), 1e-6);
  EXPECT_NEAR(p->y(), 360 * (1 - c.shift_y), 1e-6);
  // chase: the eye is fixed relative to the body, behind, to the left and above
  Camera d = make_camera(ViewMode::Chase, Vec3(13, -4, 1.6), 1280, 720);
  EXPECT_NEAR((d.eye - Vec3(13, -4, 1.6)).norm(), (c.eye - Vec3(3, 1, 1.6)).norm(), 1e-9);
  EXPECT_LT(c.eye.x(), 3.0);
  EXPECT_GT(c.eye.y(), 1.0);
  EXPECT_GT(c.eye.z(), 1.6);
  EXPECT_FALSE(c.project(c.eye + (c.eye - c.target)));  // behind the eye
}

TEST(Camera, ParsesViews) {
  EXPECT_EQ(parse_view("chase"), ViewMode::Chase);
  EXPECT_EQ(parse_view("top"), ViewMode::Top);
  EXPECT_FALSE(parse_view("sideways"));
}

TEST(FrameSchedule, FrameIShowsTheTickNearestToIOverFps) {
  EXPECT_EQ(frame_count(10.0, 30.0), 300);
  EXPECT_EQ(frame_count(0.05, 30.0), 2);  // round(1.5) = 2
  EXPECT_EQ(frame_tick(1, 30.0, 0.01), 3);
  EXPECT_EQ(frame_tick(2, 30.0, 0.01), 7);
  EXPECT_EQ(frame_tick(3, 30.0, 0.01), 10);
  EXPECT_EQ(frame_tick(300, 30.0, 0.01), 1000);
  for (int64_t k = 0; k < 2000; ++k) {
    const int64_t i = last_frame_at_or_before(k, 30.0, 0.01);
    EXPECT_LE(frame_tick(i, 30.0, 0.01), k);
    EXPECT_GT(frame_tick(i + 1, 30.0, 0.01), k);
  }
}

TEST(ImageIo, PngRoundTrip) {
  std::vector<uint8_t> img(size_t(40) * 20 * 4);
  for (size_t i = 0; i < img.size(); ++i) img[i] = (i % 4 == 3) ? 255 : uint8_t(i * 7);
  const std::string p = "/tmp/asv_display_test_" + std::to_string(::getpid()) + ".png";
  write_png_atomic(p, img.data(), 40, 20);
  std::vector<uint8_t> back;
  int w = 0, h = 0;
  ASSERT_TRUE(read_png(p, back, w, h));
  EXPECT_EQ(w, 40);
  EXPECT_EQ(h, 20);
  EXPECT_EQ(back, img);
  std::remove(p.c_str());
  EXPECT_NE(check_writable_file("/nonexistent-dir/x.png"), "");
}

namespace {
// A standing pose: every foot at its volume's centre on the ground, legs 1, 4, 5 in support.
SceneState standing_pose() {
  SceneState s;
  s.have_body = true;
  s.body.tick = 1;
  s.body.t = 0.01;
  s.body.dt = 0.01;
  s.body.gait = 1;
  s.body.position[2] = 1.6;
  s.body.period = 1e6;
  s.body.stability_margin = 0.3;
  for (int leg = 1; leg <= 6; ++leg) {
    leg_state_t& l = s.legs[leg - 1];
    const WorkingVolume v = constrained_working_volume(leg);
    const Vec3 fb(v.x.center + (leg % 2 ? 0.1 : -0.1), v.y.center, -1.6 + (leg == 2 || leg == 3 ? 0.3 : 0.0));
    const LegSolution sol = solve_leg(leg, fb, v);
    l.leg = int8_t(leg);
    l.tick = 1;
    l.sub_phase = (leg == 2 || leg == 3) ? leg_state_t::SUB_TRANSFER : leg_state_t::SUB_SUPPORT;
    for (int k = 0; k < 3; ++k) {
      l.foot_body[k] = fb[k];
      l.foot_earth[k] = fb[k] + s.body.position[k];
    }
    l.d1 = sol.q.d1;
    l.d2 = sol.q.d2;
    l.theta = sol.q.theta;
    l.linkage_closed = sol.link.has_value();
    if (sol.link) {
      l.alpha = sol.link->alpha;
      l.gamma = sol.link->gamma;
      for (int k = 0; k < 3; ++k) l.knee[k] = sol.link->knee[k];
    }
    s.have_leg[leg - 1] = true;
  }
  return s;
}

bool near(const uint8_t* p, Rgb8 c, int tol = 12) {
  return std::abs(p[0] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.b) <= tol;
}
}  // namespace

TEST(Renderer, FeetLandOnTheirColourAtTheirProjection) {
  RenderOptions o;
  o.width = 640;
  o.height = 360;
  for (ViewMode v : {ViewMode::Chase, ViewMode::Side}) {
    o.view = v;
    Renderer r(o);
    const SceneState s = standing_pose();
    const uint8_t* img = r.render(s);
    const Camera cam = r.camera(s);
    // the feet nearest the camera: the left ones in the chase view, the right ones from the side
    for (int leg : v == ViewMode::Chase ? std::vector<int>{1, 3, 5} : std::vector<int>{2, 4, 6}) {
      const leg_state_t& l = s.legs[leg - 1];
      const auto p = cam.project(Vec3(l.foot_earth[0], l.foot_earth[1], l.foot_earth[2]));
      ASSERT_TRUE(p);
      const int x = int(p->x()), y = int(p->y());
      ASSERT_TRUE(x >= 0 && x < 640 && y >= 0 && y < 360);
      const uint8_t* px = img + (size_t(y) * 640 + x) * 4;
      const Rgb8 want = l.sub_phase == leg_state_t::SUB_SUPPORT ? kFootSupport : kFootAir;
      EXPECT_TRUE(near(px, want)) << to_string(v) << " leg " << leg << " at " << x << "," << y << ": " << int(px[0])
                                  << "," << int(px[1]) << "," << int(px[2]);
    }
  }
}

TEST(Renderer, WarningBoxesFollowTheWarningBits) {
  RenderOptions o;
  o.width = 640;
  o.height = 360;
  Renderer r(o);
  SceneState s = standing_pose();
  auto centre = [&](const uint8_t* img, const Rect& b) {
    return img + (size_t(b.y + b.h / 6) * 640 + b.x + b.w / 8) * 4;
  };
  const uint8_t* img = r.render(s);
  EXPECT_FALSE(near(centre(img, r.layout().warn_cwv), kWarnCwv, 30));
  EXPECT_FALSE(near(centre(img, r.layout().warn_decel), kWarnDecel, 30));
  s.body.warnings = body_state_t::WARN_OUTSIDE_CWV | body_state_t::WARN_DECELERATION;
  img = r.render(s);
  EXPECT_TRUE(near(centre(img, r.layout().warn_cwv), kWarnCwv, 2));
  EXPECT_TRUE(near(centre(img, r.layout().warn_decel), kWarnDecel, 2));
}

TEST(Renderer, OpenLinkageIsDrawnInTheWarningColour) {
  RenderOptions o;
  o.width = 640;
  o.height = 360;
  o.view = ViewMode::Side;
  o.panels = false;
  Renderer r(o);
  SceneState s = standing_pose();
  leg_state_t& l = s.legs[3];  // leg 4, right middle: nearest the side camera
  l.linkage_closed = false;
  const uint8_t* img = r.render(s);
  const Camera cam = r.camera(s);
  const Vec3 hip = baseplate_to_body(4, l.theta, {0.0, 0.0});
  const Vec3 mid = 0.5 * (hip + Vec3(l.foot_body[0], l.foot_body[1], l.foot_body[2])) + Vec3(0, 0, 1.6);
  const auto p = cam.project(mid);
  ASSERT_TRUE(p);
  int hits = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      hits += near(img + (size_t(int(p->y()) + dy) * 640 + int(p->x()) + dx) * 4, kLinkageOpen, 90);
  EXPECT_GT(hits, 0);
}
