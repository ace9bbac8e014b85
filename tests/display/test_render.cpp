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

namespace {
// The standing pose with a physical plant state whose true body stands `dy` to the left of the supervisor's, the
// legs at the same joints, legs 1, 4, 5 in contact.
SceneState with_plant(double dy) {
  SceneState s = standing_pose();
  plant_state_t p{};
  p.tick = s.body.tick;
  for (int k = 0; k < 3; ++k) p.position[k] = s.body.position[k], p.euler[k] = s.body.euler[k];
  p.position[1] += dy;
  for (int i = 0; i < 6; ++i) {
    const leg_state_t& l = s.legs[i];
    p.joints[i][0] = l.d1, p.joints[i][1] = l.d2, p.joints[i][2] = l.theta;
    for (int k = 0; k < 3; ++k) p.foot_earth[i][k] = l.foot_earth[k] + (k == 1 ? dy : 0.0);
    p.contact[i] = l.sub_phase == leg_state_t::SUB_SUPPORT;
  }
  s.plant = p;
  return s;
}

int count_near(const uint8_t* img, int w, int x0, int y0, int x1, int y1, Rgb8 c, int tol) {
  int n = 0;
  for (int y = std::max(0, y0); y < y1; ++y)
    for (int x = std::max(0, x0); x < x1; ++x) n += near(img + (size_t(y) * w + x) * 4, c, tol);
  return n;
}
}  // namespace

TEST(Renderer, TruePoseSceneTakesThePlantsPoseJointsAndContacts) {
  SceneState s = with_plant(0.8);
  s.plant->euler[2] = 0.1;
  s.plant->joints[0][0] += 0.05;  // leg 1's d1 measured 5 cm longer than commanded
  s.plant->contact[1] = true;     // leg 2 (in transfer) touches
  const SceneState t = true_pose_scene(s);
  EXPECT_DOUBLE_EQ(t.body.position[1], s.body.position[1] + 0.8);
  EXPECT_DOUBLE_EQ(t.body.euler[2], 0.1);
  EXPECT_DOUBLE_EQ(t.legs[0].d1, s.legs[0].d1 + 0.05);
  const Vec3 fk = forward_kinematics(1, {t.legs[0].d1, t.legs[0].d2, t.legs[0].theta});
  EXPECT_NEAR(t.legs[0].foot_body[2], fk.z(), 1e-12);
  EXPECT_LT(t.legs[0].foot_body[2], s.legs[0].foot_body[2] - 0.1);  // 4 d1: 0.2 m lower in the body
  EXPECT_EQ(t.legs[1].sub_phase, leg_state_t::SUB_SUPPORT);
  EXPECT_EQ(t.legs[2].sub_phase, leg_state_t::SUB_TRANSFER);
  EXPECT_DOUBLE_EQ(t.legs[4].foot_earth[1], s.legs[4].foot_earth[1] + 0.8);
  SceneState none = standing_pose();
  EXPECT_DOUBLE_EQ(true_pose_scene(none).body.position[2], none.body.position[2]);  // no plant: as it is
}

TEST(Renderer, DrawsTheTruePoseAndTheCommandedOneAsAGhost) {
  RenderOptions o;
  o.width = 640;
  o.height = 360;
  o.view = ViewMode::Free;
  o.free.eye = Vec3(-7.0, 1.25, 13.0);
  o.free.target = Vec3(0.0, 1.25, 0.0);
  o.panels = false;
  o.shadows = false;
  const double dy = 2.5;
  const SceneState a = with_plant(dy);  // true pose 2.5 m to the left, the commanded one as the ghost
  SceneState b = true_pose_scene(a);    // the true vehicle alone, no ghost
  b.plant.reset();
  const SceneState c = standing_pose();  // the commanded vehicle alone (as without the plant)
  Renderer r(o);
  const std::vector<uint8_t> ia(r.render(a), r.render(a) + size_t(640) * 360 * 4);
  const std::vector<uint8_t> ib(r.render(b), r.render(b) + size_t(640) * 360 * 4);
  const std::vector<uint8_t> ic(r.render(c), r.render(c) + size_t(640) * 360 * 4);
  const Camera cam = r.camera(a);
  const auto pt = cam.project(Vec3(0.0, dy, 1.6 + 0.22));   // the top of the true body
  const auto pc = cam.project(Vec3(0.0, 0.0, 1.6 + 0.22));  // the top of the commanded body
  ASSERT_TRUE(pt && pc);
  auto px = [](const std::vector<uint8_t>& img, const Eigen::Vector2d& p) {
    return &img[(size_t(p.y()) * 640 + size_t(p.x())) * 4];
  };
  // the solid vehicle stands at the true pose: there the frame is the true vehicle's (b), which the commanded
  // vehicle's (c) is not
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(px(ia, *pt)[k], px(ib, *pt)[k], 3) << k;
  EXPECT_FALSE(near(px(ic, *pt), Rgb8{px(ia, *pt)[0], px(ia, *pt)[1], px(ia, *pt)[2]}, 3));
  // the ghost: outline pixels around the commanded body's place, none without the plant state
  const int x0 = int(pc->x()) - 60, x1 = int(pc->x()) + 60, y0 = int(pc->y()) - 40, y1 = int(pc->y()) + 40;
  const int ghost_a = count_near(ia.data(), 640, x0, y0, x1, y1, kGhost, 10);
  const int ghost_b = count_near(ib.data(), 640, x0, y0, x1, y1, kGhost, 10);
  EXPECT_GT(ghost_a, 100) << "ghost pixels near the commanded body";
  EXPECT_EQ(ghost_b, 0);
  // with true_pose off the plant state is ignored: the frame is the commanded vehicle's
  o.true_pose = false;
  Renderer rc(o);
  const uint8_t* id = rc.render(a);
  EXPECT_EQ(std::vector<uint8_t>(id, id + size_t(640) * 360 * 4), ic);
}

namespace {
// The standing pose with a dynamics estimate: the ZMP 0.3 m ahead of the CG's projection, legs 1, 4, 5 carrying
// 8.8 kN each and leg 1 also 3 kN forward.
SceneState with_dynamics() {
  SceneState s = standing_pose();
  dynamics_t d{};
  d.tick = s.body.tick;
  d.support_mask = 0b011001;  // legs 1, 4, 5
  d.zmp[0] = 0.3, d.zmp[1] = 0.0;
  d.zmp_margin = 0.2;
  d.feasible = true;
  for (int leg : {1, 4, 5}) d.foot_force[leg - 1][2] = 8800.0;
  d.foot_force[0][0] = 3000.0;
  d.actuator_force[0][0] = 40e3;  // half of d1's 80 kN
  d.actuator_force[3][1] = 50e3;  // beyond d2's 40 kN: red
  s.dynamics = d;
  return s;
}
}  // namespace

TEST(Renderer, ForcesShowTheZmpTheFootForcesAndTheActuatorLoads) {
  RenderOptions o;
  o.width = 1280;
  o.height = 720;
  o.view = ViewMode::Free;
  o.free.eye = Vec3(-6.0, -6.0, 9.0);
  o.free.target = Vec3(0.0, 0.0, 0.5);
  o.shadows = false;
  const SceneState s = with_dynamics();
  SceneState plain = s;
  plain.dynamics.reset();
  Renderer off(o);
  const std::vector<uint8_t> i_off(off.render(s), off.render(s) + size_t(1280) * 720 * 4);
  const std::vector<uint8_t> i_plain(off.render(plain), off.render(plain) + size_t(1280) * 720 * 4);
  // without the option the estimate is not drawn; the panel appears with the estimate only
  o.forces = true;
  Renderer on(o);
  const std::vector<uint8_t> i_on(on.render(s), on.render(s) + size_t(1280) * 720 * 4);
  const std::vector<uint8_t> i_on_plain(on.render(plain), on.render(plain) + size_t(1280) * 720 * 4);
  EXPECT_EQ(i_on_plain, i_plain);
  const Layout& l = on.layout();
  const Rect& p = l.loads;
  // the ZMP's disc at its projection, seen through the body from above
  RenderOptions top = o;
  top.view = ViewMode::Top;
  Renderer rt(top);
  const uint8_t* it = rt.render(s);
  const auto z = rt.camera(s).project(Vec3(0.3, 0.0, 0.014));
  ASSERT_TRUE(z);
  EXPECT_TRUE(near(it + (size_t(z->y()) * 1280 + size_t(z->x())) * 4, kZmp, 20));
  const Camera cam = on.camera(s);
  // an arrow above each loaded foot (0.88 m long), none above a foot in the air
  for (int leg = 1; leg <= 6; ++leg) {
    const leg_state_t& f = s.legs[leg - 1];
    const auto q = cam.project(Vec3(f.foot_earth[0], f.foot_earth[1], f.foot_earth[2] + 0.5));
    ASSERT_TRUE(q);
    const int n =
        count_near(i_on.data(), 1280, int(q->x()) - 6, int(q->y()) - 6, int(q->x()) + 6, int(q->y()) + 6, kForce, 25);
    const bool loaded = leg == 1 || leg == 4 || leg == 5;
    if (loaded) {
      EXPECT_GT(n, 0) << "leg " << leg;
    } else {
      EXPECT_EQ(n, 0) << "leg " << leg;
    }
  }
  // the panel: its bars in the force colour and the overloaded one in red, only with the option
  const int bars = count_near(i_on.data(), 1280, p.x, p.y, p.x + p.w, p.y + p.h, kForce, 25);
  const int red = count_near(i_on.data(), 1280, p.x, p.y, p.x + p.w, p.y + p.h, Rgb8{242, 25, 25}, 25);
  EXPECT_GT(bars, 50);
  EXPECT_GT(red, 50);
  EXPECT_EQ(count_near(i_off.data(), 1280, p.x, p.y, p.x + p.w, p.y + p.h, kForce, 25), 0);
}
