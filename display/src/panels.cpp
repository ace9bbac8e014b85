#include "panels.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "asv/constants.hpp"
#include "asv/lcm_glue.hpp"

namespace asv::render {

namespace {
void rect(const Rect& r, float cr, float cg, float cb, float a) {
  glColor4f(cr, cg, cb, a);
  glBegin(GL_QUADS);
  glVertex2i(r.x, r.y);
  glVertex2i(r.x, r.y + r.h);
  glVertex2i(r.x + r.w, r.y + r.h);
  glVertex2i(r.x + r.w, r.y);
  glEnd();
}
void rectf(float x, float y, float w, float h) {
  glBegin(GL_QUADS);
  glVertex2f(x, y);
  glVertex2f(x, y + h);
  glVertex2f(x + w, y + h);
  glVertex2f(x + w, y);
  glEnd();
}
void frame(const Rect& r, float lw) {
  glLineWidth(lw);
  glBegin(GL_LINE_LOOP);
  glVertex2f(r.x + 0.5f, r.y + 0.5f);
  glVertex2f(r.x + 0.5f, r.y + r.h - 0.5f);
  glVertex2f(r.x + r.w - 0.5f, r.y + r.h - 0.5f);
  glVertex2f(r.x + r.w - 0.5f, r.y + 0.5f);
  glEnd();
}
std::string fmt(const char* f, double v) {
  char b[64];
  if (!std::isfinite(v)) return "  nan";
  std::snprintf(b, sizeof b, f, v);
  return b;
}
const char* gait_name(int g) {
  if (g == body_state_t::GAIT_CREEP) return "FTL CREEP";  // docs/creep.md
  return g == 2 ? "FOLLOW-THE-LEADER" : g == 1 ? "WAVE GAIT" : "?";
}
const char* mode_name(int m) {
  switch (m) {
    case body_state_t::MODE_STANDING:
      return "STANDING";
    case body_state_t::MODE_WALKING:
      return "WALKING";
    case body_state_t::MODE_SAFE_STOP:
      return "SAFE STOP";
    case body_state_t::MODE_FAULT:
      return "FAULT";
  }
  return "?";
}
char sub_letter(int s) { return "SLTP"[std::clamp(s, 0, 3)]; }
constexpr double kDeg = 180.0 / M_PI;
}  // namespace

Panels::Panels(const Layout& l, int w, int h) : l_(l), w_(w), h_(h) {
  const double s = l.scale;
  auto px = [s](double p) { return std::max(5, int(std::lround(p * (s < 0.5 ? 1.6 * s : s)))); };
  mono_ = std::make_unique<Font>(find_font("DejaVuSansMono.ttf"), px(13));
  small_ = std::make_unique<Font>(find_font("DejaVuSans.ttf"), px(12));
  bold_ = std::make_unique<Font>(find_font("DejaVuSans-Bold.ttf"), px(15));
  big_ = std::make_unique<Font>(find_font("DejaVuSans-Bold.ttf"), px(22));
}

void Panels::draw(const SceneState& s) const {
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, w_, h_, 0, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_LIGHTING);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  if (l_.scale >= 0.5) {
    header(s);
    status(s);
    control(s);
    legend();
    events(s);
    if (s.dynamics) loads(s);
  } else {
    // small images (thumbnails, golden images): the time and the warnings only
    const float k = float(l_.scale);
    Rect r = l_.header;
    r.h = int(34 * k);
    rect(r, 0.05f, 0.07f, 0.12f, 0.78f);
    glColor3f(1, 1, 1);
    big_->draw(r.x + 10 * k, r.y + 26 * k, "t = " + fmt("%.2f", s.have_body ? s.body.t : 0.0) + " s");
  }
  warnings(s);
  glDisable(GL_BLEND);
}

void Panels::header(const SceneState& s) const {
  const Rect& r = l_.header;
  const float k = float(l_.scale);
  rect(r, 0.05f, 0.07f, 0.12f, 0.78f);
  glColor3f(1, 1, 1);
  const double t = s.have_body ? s.body.t : 0.0;
  big_->draw(r.x + 10 * k, r.y + 28 * k, "ASV   t = " + fmt("%.2f", t) + " s");
  const bool bad = s.body.mode == body_state_t::MODE_SAFE_STOP || s.body.mode == body_state_t::MODE_FAULT;
  glColor3f(1.0f, 0.85f, 0.2f);
  float x = r.x + 10 * k;
  x += bold_->draw(x, r.y + 50 * k, s.have_body ? gait_name(s.body.gait) : "waiting for BODY_STATE");
  if (s.have_body) {
    if (bad)
      glColor3f(1.0f, 0.3f, 0.3f);
    else
      glColor3f(0.8f, 0.9f, 1.0f);
    bold_->draw(x + 12 * k, r.y + 50 * k, mode_name(s.body.mode));
    glColor3f(0.75f, 0.8f, 0.85f);
    std::string dir =
        s.body.gait == 1 ? (s.body.wave_direction == body_state_t::DIR_FORWARD ? "forward" : "backward") : "";
    small_->draw(r.x + 10 * k, r.y + 67 * k,
                 "tick " + std::to_string(s.body.tick) + (dir.empty() ? "" : "   wave direction " + dir) +
                     "   margin " + fmt("%.2f", s.body.stability_margin) + " m");
  }
}

void Panels::status(const SceneState& s) const {
  const Rect& r = l_.status;
  const float k = float(l_.scale);
  // status.c: a yellow report in a black frame
  rect(r, 0.02f, 0.02f, 0.02f, 0.85f);
  Rect in{r.x + int(4 * k), r.y + int(4 * k), r.w - int(8 * k), r.h - int(8 * k)};
  rect(in, 0.98f, 0.86f, 0.25f, 0.93f);
  glColor3f(0.05f, 0.05f, 0.05f);
  const float lh = std::max(7.f, 17.0f * k);
  float y = in.y + 17 * k;
  const float x0 = in.x + 8 * k;
  bold_->draw(x0, y, "STATUS REPORT");
  y += lh * 1.25f;
  const body_state_t& b = s.body;
  auto row3 = [&](const char* label, double a, double c, double d, const char* f) {
    char line[128];
    std::snprintf(line, sizeof line, "%-13s%8s%8s%8s", label, fmt(f, a).c_str(), fmt(f, c).c_str(), fmt(f, d).c_str());
    mono_->draw(x0, y, line);
    y += lh;
  };
  char line[160];
  std::snprintf(line, sizeof line, "%-13s%8s%8s%8s", "", "X", "Y", "Z");
  mono_->draw(x0, y, line);
  y += lh;
  row3("ordered rate", b.ordered_rates[0], b.ordered_rates[1], b.ordered_rates[5], "%.2f");
  row3("trans rate", b.rates[0], b.rates[1], b.rates[2], "%.2f");
  row3("rot rate", b.rates[3], b.rates[4], b.rates[5], "%.2f");
  row3("position", b.position[0], b.position[1], b.position[2], "%.2f");
  std::snprintf(line, sizeof line, "%-13s%8s%8s%8s", "", "ROLL", "ELEV", "AZIM");
  mono_->draw(x0, y, line);
  y += lh;
  row3("attitude [°]", b.euler[0] * kDeg, b.euler[1] * kDeg, b.euler[2] * kDeg, "%.1f");
  const double per = std::fabs(b.period) >= 5e5 ? INFINITY : b.period;
  std::snprintf(line, sizeof line, "%-13s%8s%s   phase %.2f", "period [s]",
                std::isinf(per) ? "∞" : fmt("%.3f", per).c_str(), std::isinf(per) ? "       " : "", b.body_phase);
  mono_->draw(x0, y,
              std::isinf(per) ? std::string("period [s]          ∞   phase ") + fmt("%.2f", b.body_phase) : line);
  y += lh * 1.35f;
  // the feet: body frame [m], leg angles [deg]
  std::string hdr = "leg   ";
  for (int i = 1; i <= 6; ++i) hdr += "     " + std::to_string(i);
  mono_->draw(x0, y, hdr);
  y += lh;
  auto legrow = [&](const char* label, auto value, const char* f) {
    std::string ln = label;
    ln.resize(6, ' ');
    for (int i = 0; i < 6; ++i) {
      char c[16];
      if (!s.have_leg[i])
        std::snprintf(c, sizeof c, "%6s", "-");
      else {
        const double v = value(s.legs[i]);
        if (std::isfinite(v))
          std::snprintf(c, sizeof c, f, v);
        else
          std::snprintf(c, sizeof c, "%6s", "--");
      }
      ln += c;
    }
    mono_->draw(x0, y, ln);
    y += lh;
  };
  legrow(
      "x ft", [](const leg_state_t& l) { return l.foot_body[0]; }, "%6.2f");
  legrow(
      "y ft", [](const leg_state_t& l) { return l.foot_body[1]; }, "%6.2f");
  legrow(
      "z ft", [](const leg_state_t& l) { return l.foot_body[2]; }, "%6.2f");
  legrow(
      "alpha", [](const leg_state_t& l) { return l.linkage_closed ? l.alpha * kDeg : NAN; }, "%6.1f");
  legrow(
      "gamma", [](const leg_state_t& l) { return l.linkage_closed ? l.gamma * kDeg : NAN; }, "%6.1f");
  legrow(
      "theta", [](const leg_state_t& l) { return l.theta * kDeg; }, "%6.1f");
  std::string ph = "phase ";
  for (int i = 0; i < 6; ++i) {
    ph += "     ";
    ph += s.have_leg[i] ? sub_letter(s.legs[i].sub_phase) : '-';
  }
  mono_->draw(x0, y, ph);
  y += lh;
  glColor3f(0.25f, 0.2f, 0.05f);
  small_->draw(x0, y + 2 * k, "feet: body frame [m]; angles [°]");
  small_->draw(x0, y + 2 * k + lh, "S support  L lift-off  T transfer  P placement");
}

void Panels::control(const SceneState& s) const {
  const Rect& r = l_.control;
  const float k = float(l_.scale);
  rect(r, 0.05f, 0.07f, 0.12f, 0.78f);
  const body_state_t& b = s.body;
  glColor3f(1, 1, 1);
  bold_->draw(r.x + 10 * k, r.y + 20 * k, "CONTROL");
  float lx = r.x + 95 * k;
  glColor3ub(250, 215, 0);
  lx += small_->draw(lx, r.y + 20 * k, "■ ordered  ");
  glColor3ub(235, 45, 35);
  small_->draw(lx, r.y + 20 * k, "■ actual");
  if (b.input_stop) {
    glColor3f(1.f, 0.4f, 0.3f);
    bold_->draw(r.x + r.w - 64 * k, r.y + 20 * k, "STOP");
  }
  if (b.gait == 2 || b.gait == body_state_t::GAIT_CREEP) {
    // FTL (and creep, which is steered as FTL): the steering point's velocity as a joystick vector (up = body forward,
    // left = left)
    const float R = 70 * k, cx = r.x + 95 * k, cy = r.y + 30 * k + R + 12 * k;
    glColor4f(1, 1, 1, 0.6f);
    glLineWidth(std::max(1.f, k));
    glBegin(GL_LINE_LOOP);
    for (int i = 0; i < 64; ++i) glVertex2f(cx + R * std::cos(i * M_PI / 32), cy + R * std::sin(i * M_PI / 32));
    glEnd();
    glBegin(GL_LINES);
    glVertex2f(cx - R, cy);
    glVertex2f(cx + R, cy);
    glVertex2f(cx, cy - R);
    glVertex2f(cx, cy + R);
    // heading limits +-0.375 rad
    for (double a : {-0.375, 0.375}) {
      glVertex2f(cx, cy);
      glVertex2f(cx - R * std::sin(a), cy - R * std::cos(a));
    }
    glEnd();
    auto arrow = [&](double fwd, double left, float lw) {  // [m/s], radius = 1 m/s
      const float ex = cx - float(left) * R, ey = cy - float(fwd) * R;
      glLineWidth(lw);
      glBegin(GL_LINES);
      glVertex2f(cx, cy);
      glVertex2f(ex, ey);
      glEnd();
      rectf(ex - 3 * k, ey - 3 * k, 6 * k, 6 * k);
    };
    const double sp = b.input_speed, hd = b.input_heading;
    const double afwd = b.rates[0], aleft = b.rates[1] + b.rates[5] * thesis::kHalfLength;
    glColor3ub(250, 215, 0);
    arrow(sp * std::cos(hd), sp * std::sin(hd), std::max(1.f, 5 * k));
    glColor3ub(235, 45, 35);
    arrow(afwd, aleft, std::max(1.f, 2.5f * k));
    const float tx = r.x + 185 * k;
    float y = r.y + 52 * k;
    const float lh = 17 * k;
    glColor3f(0.85f, 0.9f, 1.f);
    small_->draw(tx, y, "steering point");
    y += lh * 1.2f;
    glColor3ub(250, 215, 0);
    mono_->draw(tx, y, "speed  " + fmt("%5.2f", sp) + " m/s");
    y += lh;
    mono_->draw(tx, y, "head   " + fmt("%5.2f", hd) + " rad");
    y += lh * 1.3f;
    glColor3ub(255, 90, 80);
    mono_->draw(tx, y, "speed  " + fmt("%5.2f", std::hypot(afwd, aleft)) + " m/s");
    y += lh;
    mono_->draw(tx, y, "head   " + fmt("%5.2f", std::atan2(aleft, std::max(1e-9, afwd))) + " rad");
    y += lh * 1.3f;
    glColor3f(0.75f, 0.8f, 0.85f);
    small_->draw(tx, y, "circle: 1.0 m/s");
    return;
  }
  // wave gait: driver.c's bars, ordered (yellow) above actual (red), centred at zero
  struct Bar {
    const char* name;
    const char* unit;
    double range, ordered, actual;
  };
  const Bar bars[3] = {{"vx", "m/s", 2.0, b.ordered_rates[0], b.rates[0]},
                       {"vy", "m/s", 1.0, b.ordered_rates[1], b.rates[1]},
                       {"wz", "rad/s", 1.0, b.ordered_rates[5], b.rates[5]}};
  const float bx = r.x + 52 * k, bw = 200 * k, bh = 14 * k;
  for (int i = 0; i < 3; ++i) {
    const Bar& bar = bars[i];
    const float y = r.y + 40 * k + i * 56 * k;
    glColor3f(0.9f, 0.92f, 0.95f);
    bold_->draw(r.x + 12 * k, y + bh + 6 * k, bar.name);
    glColor4f(1, 1, 1, 0.15f);
    rectf(bx, y, bw, 2 * bh + 6 * k);
    glColor4f(1, 1, 1, 0.8f);
    rectf(bx + bw / 2 - 0.5f * k, y - 3 * k, std::max(1.f, k), 2 * bh + 12 * k);
    auto val = [&](double v) { return float(std::clamp(v / bar.range, -1.0, 1.0)) * bw / 2; };
    const float o = val(bar.ordered), a = val(bar.actual);
    glColor3ub(250, 215, 0);
    rectf(bx + bw / 2 + std::min(0.f, o), y + 2 * k, std::fabs(o), bh - 2 * k);
    glColor3ub(235, 45, 35);
    rectf(bx + bw / 2 + std::min(0.f, a), y + bh + 4 * k, std::fabs(a), bh - 2 * k);
    glColor3ub(250, 215, 0);
    mono_->draw(bx + bw + 8 * k, y + bh - 2 * k, fmt("%6.2f", bar.ordered));
    glColor3ub(255, 90, 80);
    mono_->draw(bx + bw + 8 * k, y + 2 * bh + 4 * k, fmt("%6.2f", bar.actual));
    glColor3f(0.7f, 0.75f, 0.8f);
    small_->draw(bx, y + 2 * bh + 20 * k, fmt("±%.0f ", bar.range) + bar.unit);
  }
}

void Panels::warnings(const SceneState& s) const {
  if (!s.have_body) return;
  const float k = float(l_.scale);
  auto box = [&](const Rect& r, Rgb8 c, float tr, float tg, float tb, const char* text) {
    rect(r, c.r / 255.f, c.g / 255.f, c.b / 255.f, 1.f);
    glColor3f(0.f, 0.f, 0.f);
    frame(r, std::max(1.f, 2 * k));
    glColor3f(tr, tg, tb);
    const Font& f = l_.scale >= 0.5 ? *big_ : *bold_;
    const float tw = f.width(text);
    f.draw(r.x + (r.w - tw) / 2, r.y + r.h / 2 + f.ascent() * 0.4f, text);
  };
  if (s.body.warnings & body_state_t::WARN_OUTSIDE_CWV) box(l_.warn_cwv, kWarnCwv, 1, 1, 1, "OUTSIDE CWV");
  if (s.body.warnings & body_state_t::WARN_DECELERATION) box(l_.warn_decel, kWarnDecel, 0, 0, 0, "DECELERATION");
}

void Panels::legend() const {
  const Rect& r = l_.legend;
  const float k = float(l_.scale);
  rect(r, 0.05f, 0.07f, 0.12f, 0.6f);
  float x = r.x + 12 * k;
  const float y = r.y + r.h / 2 + 5 * k;
  glColor3ub(kFootSupport.r, kFootSupport.g, kFootSupport.b);
  rectf(x, y - 11 * k, 14 * k, 14 * k);
  glColor3f(1, 1, 1);
  x += 20 * k + small_->draw(x + 20 * k, y, "support foot");
  glColor3ub(kFootAir.r, kFootAir.g, kFootAir.b);
  rectf(x + 16 * k, y - 11 * k, 14 * k, 14 * k);
  glColor3f(1, 1, 1);
  small_->draw(x + 36 * k, y, "foot in air");
}

// The actuator-load panel (docs/display.md "Forces"): per leg the model's |F_d1|, |F_d2|, |tau_theta| as bars against
// the physical plant's actuator force limits (80 kN, 40 kN, 30 kN m: docs/dynamics.md "The physical plant"), then the
// ZMP's margin, the largest friction needed and the mechanical power (positive only).
void Panels::loads(const SceneState& s) const {
  const dynamics_t& d = *s.dynamics;
  const Rect& r = l_.loads;
  const float k = float(l_.scale);
  rect(r, 0.05f, 0.07f, 0.12f, 0.72f);
  glColor3f(1, 1, 1);
  bold_->draw(r.x + 10 * k, r.y + 20 * k, "ACTUATOR LOADS");
  const char* names[3] = {"d1", "d2", "theta"};
  for (int j = 0; j < 3; ++j) small_->draw(r.x + (146 + 34 * j) * k, r.y + 38 * k, names[j]);
  constexpr double kLimit[3] = {80e3, 40e3, 30e3};
  const float bar_w = 28 * k, bar_h = 11 * k;
  for (int i = 0; i < 6; ++i) {
    const float y = r.y + (46 + 21 * i) * k;
    const bool support = (d.support_mask >> i) & 1;
    glColor3f(1, 1, 1);
    mono_->draw(r.x + 10 * k, y + bar_h, "L" + std::to_string(i + 1) + (support ? " S" : " -"));
    for (int j = 0; j < 3; ++j) {
      const float x = r.x + (146 + 34 * j) * k;
      glColor4f(1, 1, 1, 0.18f);
      rectf(x, y, bar_w, bar_h);
      const double f = std::abs(d.actuator_force[i][j]) / kLimit[j];
      if (!std::isfinite(f)) continue;
      if (f > 1.0)
        glColor3f(0.95f, 0.1f, 0.1f);
      else
        glColor3ub(kForce.r, kForce.g, kForce.b);
      rectf(x, y, float(std::min(1.0, f)) * bar_w, bar_h);
    }
  }
  glColor3f(1, 1, 1);
  const float y = r.y + 190 * k;
  mono_->draw(r.x + 10 * k, y, "ZMP margin " + fmt("%6.3f", d.zmp_margin) + " m" + (d.feasible ? "" : " !"));
  mono_->draw(r.x + 10 * k, y + 17 * k, "friction   " + fmt("%6.2f", d.max_friction));
  mono_->draw(r.x + 10 * k, y + 34 * k, "power+ " + fmt("%8.0f", d.power_positive) + " W");
}

void Panels::events(const SceneState& s) const {
  // events of severity >= WARNING from the last 20 s of simulation time, newest last
  std::vector<const event_t*> shown;
  for (const event_t& e : s.events)
    if (!s.have_body || e.t <= s.body.t + 1e-9) {
      if (s.have_body && e.t < s.body.t - 20.0) continue;
      shown.push_back(&e);
    }
  if (shown.empty()) return;
  if (shown.size() > 4) shown.erase(shown.begin(), shown.end() - 4);
  const Rect& r = l_.events;
  const float k = float(l_.scale);
  rect(r, 0.08f, 0.04f, 0.04f, 0.72f);
  float y = r.y + 19 * k;
  for (const event_t* e : shown) {
    if (e->severity >= event_t::SEV_ERROR)
      glColor3f(1.f, 0.35f, 0.3f);
    else
      glColor3f(1.f, 0.8f, 0.3f);
    std::string line = fmt("%7.2f s  ", e->t) + (e->severity >= event_t::SEV_ERROR ? "ERROR  " : "WARNING  ") +
                       get_text(e->process) + ": " + get_text(e->text);
    if (line.size() > 150) line = line.substr(0, 147) + "...";
    small_->draw(r.x + 10 * k, y, line);
    y += 19 * k;
  }
}

}  // namespace asv::render
