#include "asv/render/renderer.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "asv/leg_kinematics.hpp"
#include "asv/stability.hpp"
#include "asv/working_volume.hpp"
#include "panels.hpp"
#include "terrain_cache.hpp"

namespace asv::render {

namespace {
void gl_colour(Rgb8 c, float a = 1.f) { glColor4f(c.r / 255.f, c.g / 255.f, c.b / 255.f, a); }

Mat4 body_to_earth(const body_state_t& b) {
  const Eigen::Affine3d h = Eigen::Translation3d(b.position[0], b.position[1], b.position[2]) *
                            Eigen::AngleAxisd(b.euler[2], Vec3::UnitZ()) *
                            Eigen::AngleAxisd(b.euler[1], Vec3::UnitY()) * Eigen::AngleAxisd(b.euler[0], Vec3::UnitX());
  return h.matrix();
}

bool finite3(const double* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// A unit box [0,1]x[-.5,.5]x[-.5,.5] stretched from a to b, `w` wide along `side`, `t` thick.
void box_between(unsigned unit_box, const Vec3& a, const Vec3& b, const Vec3& side, double w, double t) {
  const Vec3 d = b - a;
  const double len = d.norm();
  if (len < 1e-6) return;
  const Vec3 x = d / len;
  Vec3 y = side - side.dot(x) * x;
  if (y.norm() < 1e-6) y = x.unitOrthogonal();
  y.normalize();
  const Vec3 z = x.cross(y);
  Mat4 m = Mat4::Identity();
  m.block<3, 1>(0, 0) = x * len;
  m.block<3, 1>(0, 1) = y * w;
  m.block<3, 1>(0, 2) = z * t;
  m.block<3, 1>(0, 3) = a;
  glPushMatrix();
  glMultMatrixd(m.data());
  glCallList(unit_box);
  glPopMatrix();
}
}  // namespace

Layout make_layout(int w, int h) {
  Layout l;
  const double s = std::min(w / 1280.0, h / 720.0);
  l.scale = s;
  auto R = [s](double x, double y, double ww, double hh) {
    return Rect{int(std::lround(x * s)), int(std::lround(y * s)), int(std::lround(ww * s)), int(std::lround(hh * s))};
  };
  l.header = R(12, 12, 372, 74);
  l.status = R(12, 94, 372, 402);
  l.control = R(12, 504, 372, 204);
  // warnings: top, right of the panels (fixed places, so they can be checked)
  l.warn_cwv = R(400, 12, 250, 46);
  l.warn_decel = R(660, 12, 250, 46);
  l.legend = Rect{w - int(std::lround(262 * s)), int(std::lround(12 * s)), int(std::lround(250 * s)),
                  int(std::lround(46 * s))};
  l.loads = Rect{w - int(std::lround(262 * s)), int(std::lround(70 * s)), int(std::lround(250 * s)),
                 int(std::lround(236 * s))};
  l.events = Rect{int(std::lround(400 * s)), h - int(std::lround(100 * s)), w - int(std::lround(412 * s)),
                  int(std::lround(88 * s))};
  return l;
}

Renderer::Renderer(const RenderOptions& o) : opt_(o), layout_(make_layout(o.width, o.height)) {
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
    throw std::runtime_error("image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                             " is outside 16x16 .. 8192x8192");
  ctx_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!ctx_) throw std::runtime_error("OSMesa: cannot create an off-screen GL context");
  gl_buf_.assign(size_t(o.width) * o.height * 4, 0);
  out_.assign(gl_buf_.size(), 0);
  if (!OSMesaMakeCurrent(ctx_, gl_buf_.data(), GL_UNSIGNED_BYTE, o.width, o.height))
    throw std::runtime_error("OSMesa: cannot make the context current");
  OSMesaPixelStore(OSMESA_Y_UP, 1);
  geo_.build();
  const unsigned char ga[3] = {kGroundA.r, kGroundA.g, kGroundA.b}, gb[3] = {kGroundB.r, kGroundB.g, kGroundB.b};
  ground_.build(72.0, ga, gb);
  panels_ = std::make_unique<Panels>(layout_, o.width, o.height);
  tcache_ = std::make_unique<TerrainCache>();
  glViewport(0, 0, o.width, o.height);
  glEnable(GL_NORMALIZE);
  glShadeModel(GL_FLAT);
  glHint(GL_FOG_HINT, GL_NICEST);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
  const float amb[] = {0.52f, 0.52f, 0.54f, 1.f}, dif[] = {0.62f, 0.60f, 0.56f, 1.f};
  const float fill[] = {0.22f, 0.24f, 0.28f, 1.f}, zero[] = {0, 0, 0, 1};
  glLightfv(GL_LIGHT1, GL_AMBIENT, zero);
  glLightfv(GL_LIGHT1, GL_DIFFUSE, fill);
  glEnable(GL_LIGHT1);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, zero);
  glLightfv(GL_LIGHT0, GL_AMBIENT, amb);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, dif);
  glEnable(GL_LIGHT0);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
}

Renderer::~Renderer() {
  panels_.reset();
  if (ctx_) OSMesaMakeCurrent(ctx_, gl_buf_.data(), GL_UNSIGNED_BYTE, opt_.width, opt_.height);
  tcache_.reset();  // its display lists, deleted in this renderer's context
  if (ctx_) OSMesaDestroyContext(ctx_);
}

Camera Renderer::camera(const SceneState& s) const {
  const Vec3 body = s.have_body ? Vec3(s.body.position[0], s.body.position[1], s.body.position[2]) : Vec3(0, 0, 1.6);
  return make_camera(opt_.view, body, opt_.width, opt_.height, opt_.free);
}

// The light comes from behind the chase camera's left shoulder, high up.
static const Vec3 kLightDir = light_direction();

void ground_fog(bool on) {
  if (!on) {
    glDisable(GL_FOG);
    return;
  }
  glEnable(GL_FOG);
  glFogi(GL_FOG_MODE, GL_LINEAR);
  glFogf(GL_FOG_START, 30.f);
  glFogf(GL_FOG_END, 75.f);
  const float fog[] = {172 / 255.f, 205 / 255.f, 235 / 255.f, 1.f};
  glFogfv(GL_FOG_COLOR, fog);
}

void Renderer::draw_sky(const Camera& cam) {
  // zenith blue at the top down to the haze (the fog colour) at the horizon, haze below it
  Vec3 f = cam.target - cam.eye;
  f.z() = 0.0;
  double hy = -1.0;  // horizon in NDC y (-1: below the image)
  if (f.norm() > 1e-6) {
    const auto p = cam.project(cam.eye + 1e5 * f.normalized());
    if (p) hy = 1.0 - 2.0 * p->y() / cam.height;
  } else {
    hy = -1.0;
  }
  hy = std::clamp(hy, -1.0, 1.0);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_LIGHTING);
  if (hy <= -1.0 + 1e-9 && f.norm() <= 1e-6) return;  // straight down: no sky
  glBegin(GL_QUADS);
  glColor3ub(62, 118, 200);
  glVertex2d(-1, 1);
  glVertex2d(1, 1);
  glColor3ub(172, 205, 235);
  glVertex2d(1, hy);
  glVertex2d(-1, hy);
  glEnd();
}

void Renderer::draw_ground(const Vec3& c) {
  // the board is shifted by whole pairs of squares so the pattern stays fixed in the earth frame
  ground_fog(true);
  ground_.draw(c.x(), c.y());
  ground_fog(false);
}

void Renderer::draw_vehicle(const SceneState& s, bool shadow) {
  const Mat4 h = body_to_earth(s.body);
  glPushMatrix();
  glMultMatrixd(h.data());
  auto part = [shadow](const Part& p) { shadow ? p.draw_shape() : p.draw(); };
  part(geo_.body);
  part(geo_.cab);
  part(geo_.eye);
  const Rgb8 kLink{60, 185, 205}, kAct{40, 150, 175}, kRod{150, 155, 160};
  for (int i = 0; i < 6; ++i) {
    if (!s.have_leg[i]) continue;
    const leg_state_t& l = s.legs[i];
    const int leg = i + 1;
    const double th = l.theta;
    const Vec3 hip = hip_position(leg);
    // housing: translate(hx, hy, hz), rotate(theta, 'X'), translate(0, l4, 0) (conwalk.c)
    glPushMatrix();
    glTranslated(hip.x(), hip.y(), hip.z());
    glRotated(th * 180.0 / M_PI, 1, 0, 0);
    glTranslated(0.0, is_left(leg) ? thesis::kL4 : -thesis::kL4, 0.0);
    if (is_rear(leg)) glRotated(180.0, 0, 0, 1);  // the rear legs are built reversed
    part(is_left(leg) ? geo_.housing_left : geo_.housing_right);
    glPopMatrix();
    const JointValues q{l.d1, l.d2, th};
    const Vec3 side(0.0, std::cos(th), std::sin(th));  // the baseplate's normal in the body frame
    const Vec3 foot(l.foot_body[0], l.foot_body[1], l.foot_body[2]);
    const Vec3 top = baseplate_to_body(leg, th, {0.0, 0.80});
    const Vec3 pivot = baseplate_to_body(leg, th, baseplate_thigh_pivot(q));
    const Vec3 act = baseplate_to_body(leg, th, baseplate_actuator(q));
    const Vec3 act0 = baseplate_to_body(leg, th, {0.0, -thesis::kL3});
    if (!shadow) gl_colour(kRod);
    box_between(geo_.unit_box, top, pivot, side, 0.06, 0.06);  // vertical (d1) actuator
    box_between(geo_.unit_box, act0, act, side, 0.05, 0.05);   // horizontal (d2) actuator
    if (l.linkage_closed && finite3(l.knee) && finite3(l.foot_body)) {
      const Vec3 knee(l.knee[0], l.knee[1], l.knee[2]);
      // lower link: from the d2 end parallel to the thigh to the shank, 4/5 of the way down
      const Vec3 on_shank = foot + 0.8 * (knee - foot);
      if (!shadow) gl_colour(kLink);
      box_between(geo_.unit_box, pivot, knee, side, 0.20, 0.14);  // thigh (upper link)
      // shank: down to the top of the foot pad (the pad stands on the foot point)
      const Vec3 ks = knee - foot;
      const Vec3 ankle = ks.z() > 1e-6 ? foot + ks * std::min(1.0, kFootPadHeight / ks.z()) : foot;
      box_between(geo_.unit_box, knee, ankle, side, 0.10, 0.12);
      if (!shadow) gl_colour(kAct);
      box_between(geo_.unit_box, act, on_shank, side, 0.17, 0.09);  // actuator (lower link)
    } else if (finite3(l.foot_body)) {
      if (!shadow) gl_colour(kLinkageOpen);
      box_between(geo_.unit_box, baseplate_to_body(leg, th, {0.0, 0.0}), foot, side, 0.10,
                  0.10);  // straight shank: no closed linkage
    }
  }
  glPopMatrix();
}

// The vehicle's outline (every face's edges, unlit, no depth writes) in the ghost colour: the supervisor's pose
// beside the true one (docs/display.md "The physical plant").
void Renderer::draw_ghost(const SceneState& s) {
  glDisable(GL_LIGHTING);
  glDisable(GL_CULL_FACE);
  glEnable(GL_BLEND);
  glDepthMask(GL_FALSE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
  gl_colour(kGhost, 0.85f);
  draw_vehicle(s, true);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glEnable(GL_CULL_FACE);
}

void Renderer::draw_feet(const SceneState& s) {
  for (int i = 0; i < 6; ++i) {
    if (!s.have_leg[i] || !finite3(s.legs[i].foot_earth)) continue;
    const leg_state_t& l = s.legs[i];
    gl_colour(l.sub_phase == leg_state_t::SUB_SUPPORT ? kFootSupport : kFootAir);
    glPushMatrix();
    glTranslated(l.foot_earth[0], l.foot_earth[1], l.foot_earth[2]);
    glScaled(kFootPadRadius, kFootPadRadius, kFootPadHeight);
    glCallList(geo_.unit_cylinder);
    glPopMatrix();
  }
}

void Renderer::update_foothold_marks(const SceneState& s) {
  for (int i = 0; i < 6; ++i) {
    if (!s.have_leg[i]) continue;
    const leg_state_t& l = s.legs[i];
    if (l.sub_phase != leg_state_t::SUB_SUPPORT || !finite3(l.foot_earth)) continue;
    const double x = l.foot_earth[0], y = l.foot_earth[1];
    bool found = false;
    for (Mark& m : marks_)
      if (std::hypot(m.x - x, m.y - y) < 0.05) {
        m.legs |= 1 << i;
        found = true;
        break;
      }
    if (!found) {
      marks_.push_back({x, y, 1 << i});
      while (marks_.size() > 240) marks_.pop_front();
    }
  }
}

void Renderer::draw_footholds(const SceneState& s) {
  update_foothold_marks(s);
  glDepthMask(GL_FALSE);
  for (const Mark& m : marks_) {
    const int n = __builtin_popcount(unsigned(m.legs));
    // used by one leg: orange; reused by a following leg (FTL): dark red
    if (n >= 2)
      glColor4f(0.55f, 0.05f, 0.05f, 0.9f);
    else
      glColor4f(0.95f, 0.55f, 0.10f, 0.9f);
    glPushMatrix();
    glTranslated(m.x, m.y, overlay_z(s, m.x, m.y, 0.004, 0.004, true));
    glScaled(0.24, 0.24, 1.0);
    glCallList(geo_.ring);
    glPopMatrix();
  }
  // the footholds selected for the next steps: yellow rings
  for (int i = 0; i < 6; ++i) {
    if (!s.have_leg[i]) continue;
    const leg_state_t& l = s.legs[i];
    if (l.sub_phase == leg_state_t::SUB_SUPPORT || !finite3(l.foothold)) continue;
    glColor4f(1.0f, 0.95f, 0.1f, 0.95f);
    glPushMatrix();
    glTranslated(l.foothold[0], l.foothold[1], overlay_z(s, l.foothold[0], l.foothold[1], 0.006, 0.006, true));
    glScaled(0.30, 0.30, 1.0);
    glCallList(geo_.ring);
    glPopMatrix();
  }
  glDepthMask(GL_TRUE);
}

void Renderer::draw_support(const SceneState& s) {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 6; ++i)
    if (s.have_leg[i] && s.legs[i].sub_phase == leg_state_t::SUB_SUPPORT && finite3(s.legs[i].foot_earth))
      pts.emplace_back(s.legs[i].foot_earth[0], s.legs[i].foot_earth[1]);
  const auto hull = convex_hull(pts);
  glDepthMask(GL_FALSE);
  if (hull.size() >= 3) {
    glColor4f(0.15f, 0.25f, 0.85f, 0.28f);
    glBegin(GL_TRIANGLE_FAN);
    for (const auto& p : hull) glVertex3d(p.x(), p.y(), overlay_z(s, p.x(), p.y(), 0.008, 0.018, false));
    glEnd();
    glLineWidth(std::max(1.f, float(2.0 * layout_.scale)));
    glColor4f(0.10f, 0.15f, 0.60f, 0.9f);
    glBegin(GL_LINE_LOOP);
    for (const auto& p : hull) glVertex3d(p.x(), p.y(), overlay_z(s, p.x(), p.y(), 0.01, 0.02, false));
    glEnd();
  }
  const bool stable = s.body.stability_margin > 0.0;
  if (stable)
    glColor4f(0.05f, 0.55f, 0.10f, 1.f);
  else
    glColor4f(0.9f, 0.05f, 0.05f, 1.f);
  glPushMatrix();
  glTranslated(s.body.position[0], s.body.position[1],
               overlay_z(s, s.body.position[0], s.body.position[1], 0.012, 0.022, false));
  glScaled(0.12, 0.12, 1.0);
  glCallList(geo_.unit_disc);
  glPopMatrix();
  glDepthMask(GL_TRUE);
}

// The dynamics estimate (docs/display.md "Forces"): the ZMP as a disc on the ground (magenta; red when no
// admissible force distribution exists) and each supporting foot's ground force as an arrow from the foot, 1 m per
// 10 kN (as the Rerun view's), over the supervisor's feet (the estimate is of the commanded motion). Drawn over the
// vehicle (no depth test), so that the body and the legs do not hide them.
void Renderer::draw_forces(const SceneState& s) {
  const dynamics_t& d = *s.dynamics;
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  if (std::isfinite(d.zmp[0]) && std::isfinite(d.zmp[1])) {
    if (d.feasible)
      glColor3ub(kZmp.r, kZmp.g, kZmp.b);
    else
      glColor3f(0.9f, 0.05f, 0.05f);
    glPushMatrix();
    glTranslated(d.zmp[0], d.zmp[1], overlay_z(s, d.zmp[0], d.zmp[1], 0.014, 0.024, false));
    glScaled(0.09, 0.09, 1.0);
    glCallList(geo_.unit_disc);
    glPopMatrix();
  }
  glDepthMask(GL_TRUE);
  constexpr double kMetresPerNewton = 1.0 / 10000.0;
  glLineWidth(std::max(1.f, float(3.0 * layout_.scale)));
  glColor3ub(kForce.r, kForce.g, kForce.b);
  for (int i = 0; i < 6; ++i) {
    if (!(d.support_mask & (1 << i)) || !s.have_leg[i] || !finite3(s.legs[i].foot_earth)) continue;
    const Vec3 p(s.legs[i].foot_earth[0], s.legs[i].foot_earth[1], s.legs[i].foot_earth[2]);
    const Vec3 f(d.foot_force[i][0], d.foot_force[i][1], d.foot_force[i][2]);
    if (!f.allFinite() || f.norm() < 1.0) continue;
    const Vec3 tip = p + kMetresPerNewton * f;
    // the shaft, and a head of two strokes in the plane of the arrow and the vertical (or x when vertical)
    const Vec3 u = f.normalized();
    Vec3 side = u.cross(Vec3::UnitZ());
    if (side.norm() < 1e-6) side = Vec3::UnitX();
    side.normalize();
    const double head = std::min(0.25, 0.3 * (tip - p).norm());
    glBegin(GL_LINES);
    glVertex3d(p.x(), p.y(), p.z());
    glVertex3d(tip.x(), tip.y(), tip.z());
    for (const double sgn : {-1.0, 1.0}) {
      const Vec3 b = tip - head * u + sgn * 0.5 * head * side;
      glVertex3d(tip.x(), tip.y(), tip.z());
      glVertex3d(b.x(), b.y(), b.z());
    }
    glEnd();
  }
  glDepthMask(GL_TRUE);
  glEnable(GL_DEPTH_TEST);
}

void Renderer::draw_volumes(const SceneState& s) {
  const Mat4 h = body_to_earth(s.body);
  glPushMatrix();
  glMultMatrixd(h.data());
  glLineWidth(std::max(1.f, float(1.5 * layout_.scale)));
  for (int leg = 1; leg <= 6; ++leg) {
    const WorkingVolume v = constrained_working_volume(leg);
    const bool out = s.have_leg[leg - 1] && (s.legs[leg - 1].warnings & leg_state_t::WARN_OUTSIDE_CWV);
    if (out)
      glColor4f(1.f, 0.1f, 0.1f, 1.f);
    else
      glColor4f(1.f, 1.f, 1.f, 0.85f);
    const double X[2] = {v.x.min, v.x.max}, Y[2] = {v.y.min, v.y.max}, Z[2] = {v.z.min, v.z.max};
    glBegin(GL_LINES);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        glVertex3d(X[0], Y[a], Z[b]);
        glVertex3d(X[1], Y[a], Z[b]);
        glVertex3d(X[a], Y[0], Z[b]);
        glVertex3d(X[a], Y[1], Z[b]);
        glVertex3d(X[a], Y[b], Z[0]);
        glVertex3d(X[a], Y[b], Z[1]);
      }
    glEnd();
  }
  glPopMatrix();
}

const uint8_t* Renderer::render(const SceneState& s) {
  // with the physical plant the vehicle stands at the true pose (v), the supervisor's (s) is the ghost
  const bool plant = s.plant && opt_.true_pose;
  const SceneState tv = plant ? true_pose_scene(s) : SceneState{};
  const SceneState& v = plant ? tv : s;
  OSMesaMakeCurrent(ctx_, gl_buf_.data(), GL_UNSIGNED_BYTE, opt_.width, opt_.height);
  glClearColor(172 / 255.f, 205 / 255.f, 235 / 255.f, 1.f);
  glClearStencil(0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  const Camera cam = camera(s);
  draw_sky(cam);
  const Mat4 proj = cam.projection(), view = cam.view();
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(proj.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(view.data());
  const float lp[] = {float(kLightDir.x()), float(kLightDir.y()), float(kLightDir.z()), 0.f};
  glLightfv(GL_LIGHT0, GL_POSITION, lp);
  const float lp1[] = {0.5f, -0.6f, 0.35f, 0.f};  // weak fill light from the other side
  glLightfv(GL_LIGHT1, GL_POSITION, lp1);

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glDisable(GL_LIGHTING);
  const Terrain* truth = s.terrain ? s.terrain->truth() : nullptr;
  if (truth)
    draw_terrain(cam, *truth);  // the true terrain instead of the level board (docs/display.md "Terrain")
  else
    draw_ground(cam.target);
  if (s.terrain && s.have_body) {
    if (opt_.map != MapMode::Off && !s.terrain->tiles().empty()) draw_map(s);
    if (opt_.scan) draw_scan(s);
  }

  if (s.have_body) {
    glEnable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    if (opt_.support) draw_support(s);
    if (opt_.footholds) draw_footholds(s);
    glEnable(GL_CULL_FACE);
    if (opt_.shadows) {
      // planar shadow on z = 0 along the light, drawn once per pixel (stencil)
      Mat4 sh = Mat4::Identity();
      sh(0, 2) = -kLightDir.x() / kLightDir.z();
      sh(1, 2) = -kLightDir.y() / kLightDir.z();
      sh(2, 2) = 0.0;
      sh(2, 3) = 0.003;
      if (truth) {  // on a terrain: on the support plane, 2 cm up (p - (n.p + d) / (n.L) L)
        const SupportPlane sp = support_plane_of(s);
        const Vec3 n = sp.normal();
        const double nl = n.dot(kLightDir), d = sp.d - 0.02;
        sh = Mat4::Identity();
        sh.block<3, 3>(0, 0) -= kLightDir * n.transpose() / nl;
        sh.block<3, 1>(0, 3) = -kLightDir * d / nl;
      }
      glEnable(GL_STENCIL_TEST);
      glStencilFunc(GL_EQUAL, 0, 0xff);
      glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
      glDepthMask(GL_FALSE);
      glDisable(GL_CULL_FACE);
      glColor4f(0.f, 0.05f, 0.f, 0.33f);
      glPushMatrix();
      glMultMatrixd(sh.data());
      draw_vehicle(v, true);
      glPopMatrix();
      glDepthMask(GL_TRUE);
      glEnable(GL_CULL_FACE);
      glDisable(GL_STENCIL_TEST);
    }
    glDisable(GL_BLEND);
    glEnable(GL_LIGHTING);
    draw_vehicle(v, false);
    glDisable(GL_LIGHTING);
    draw_feet(v);
    if (plant) draw_ghost(s);
    if (s.terrain && opt_.support_plane) draw_support_plane(s);
    if (s.terrain && opt_.probes) draw_probes(s);
    if (opt_.forces && s.dynamics) draw_forces(s);
    if (opt_.volumes) {
      glEnable(GL_BLEND);
      draw_volumes(s);
      glDisable(GL_BLEND);
    }
  }
  glDisable(GL_CULL_FACE);
  glDisable(GL_DEPTH_TEST);
  if (opt_.panels) {
    if (s.dynamics && !opt_.forces) {  // the actuator-load panel only with --forces
      SceneState t = s;
      t.dynamics.reset();
      panels_->draw(t);
    } else {
      panels_->draw(s);
    }
  }
  glFinish();
  const size_t row = size_t(opt_.width) * 4;
  for (int y = 0; y < opt_.height; ++y)
    std::memcpy(out_.data() + size_t(y) * row, gl_buf_.data() + size_t(opt_.height - 1 - y) * row, row);
  return out_.data();
}

}  // namespace asv::render
