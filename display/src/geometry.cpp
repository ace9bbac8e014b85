#include "asv/render/geometry.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace asv::render {

using V3 = Eigen::Vector3d;

void MeshBuilder::poly(std::initializer_list<std::array<double, 3>> cm, const V3& centre_cm) {
  std::vector<V3> m;
  for (const auto& p : cm) m.emplace_back(p[0] * 0.01, p[1] * 0.01, p[2] * 0.01);
  poly_m(m, centre_cm * 0.01);
}

void MeshBuilder::poly_m(const std::vector<V3>& v, const V3& centre) {
  if (v.size() < 3) return;
  V3 n = V3::Zero(), c = V3::Zero();
  for (size_t i = 0; i < v.size(); ++i) {  // Newell's normal
    const V3& a = v[i];
    const V3& b = v[(i + 1) % v.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
    c += a;
  }
  c /= double(v.size());
  if (n.norm() < 1e-12) return;
  n.normalize();
  const bool flip = n.dot(c - centre) < 0.0;
  if (flip) n = -n;
  for (size_t i = 1; i + 1 < v.size(); ++i) {
    Tri t;
    t.n = n.cast<float>();
    t.a = v[0].cast<float>();
    t.b = (flip ? v[i + 1] : v[i]).cast<float>();
    t.c = (flip ? v[i] : v[i + 1]).cast<float>();
    tris_.push_back(t);
  }
}

void MeshBuilder::emit() const {
  glBegin(GL_TRIANGLES);
  for (const Tri& t : tris_) {
    glNormal3fv(t.n.data());
    glVertex3fv(t.a.data());
    glVertex3fv(t.b.data());
    glVertex3fv(t.c.data());
  }
  glEnd();
}

void Part::draw() const {
  for (const Piece& p : pieces) {
    glColor3f(p.colour.r, p.colour.g, p.colour.b);
    glCallList(p.list);
  }
}

void Part::draw_shape() const {
  for (const Piece& p : pieces) glCallList(p.list);
}

namespace {
unsigned compile(const MeshBuilder& m) {
  const unsigned l = glGenLists(1);
  glNewList(l, GL_COMPILE);
  m.emit();
  glEndList();
  return l;
}
void add(Part& part, Rgb c, const MeshBuilder& m) {
  if (!m.empty()) part.pieces.push_back({c, compile(m)});
}

// colours (the listing's IRIS palette, a little softened)
constexpr Rgb kLtYellow{1.0f, 0.93f, 0.60f}, kYellow{0.98f, 0.80f, 0.12f}, kBlack{0.13f, 0.13f, 0.14f},
    kWhite1{0.82f, 0.83f, 0.84f}, kGlass{0.55f, 0.68f, 0.78f}, kRed{0.80f, 0.12f, 0.10f}, kHousing{0.20f, 0.50f, 0.30f},
    kSparTop{0.18f, 0.32f, 0.70f};

void build_body(Part& body) {
  const V3 c(3, 0, -40);
  MeshBuilder sides, top, front;
  sides.poly({{-200, 30, -101}, {-200, 50, 22}, {206, 50, 22}, {206, 30, -101}}, c);        // lbodyarry
  sides.poly({{-200, -30, -101}, {206, -30, -101}, {206, -50, 22}, {-200, -50, 22}}, c);    // rbodyarry
  sides.poly({{206, -30, -101}, {-200, -30, -101}, {-200, 30, -101}, {206, 30, -101}}, c);  // bbodyarry
  sides.poly({{-200, 30, -101}, {-200, -30, -101}, {-200, -50, 22}, {-200, 50, 22}}, c);    // backbodyarry
  top.poly({{-200, 50, 22}, {-200, -50, 22}, {206, -50, 22}, {206, 50, 22}}, c);            // tbodyarry
  front.poly({{206, 50, 22}, {206, -50, 22}, {206, -30, -101}, {206, 30, -101}}, c);        // blackbody
  add(body, kLtYellow, sides);
  add(body, kYellow, top);
  add(body, kBlack, front);
}

void build_cab(Part& cab) {
  const V3 c(260, 0, -10);
  MeshBuilder yellow, black, white1, glass;
  yellow.poly({{250, 33, 74}, {206, 33, 74}, {206, -33, 74}, {250, -33, 74}}, c);         // cab_top
  yellow.poly({{275, 33, 68}, {250, 33, 74}, {250, -33, 74}, {275, -33, 68}}, c);         // fwd ovhd
  yellow.poly({{275, -33, 68}, {250, -33, 74}, {206, -33, 74}, {206, -33, 68}}, c);       // rt ovhd
  yellow.poly({{206, 33, 68}, {206, 33, 74}, {250, 33, 74}, {275, 33, 68}}, c);           // lt ovhd
  black.poly({{305, -30, -101}, {206, -30, -101}, {206, 30, -101}, {305, 30, -101}}, c);  // bottom
  black.poly({{305, 30, -101}, {305, 41, -16}, {305, -41, -16}, {305, -30, -101}}, c);    // fwd support
  black.poly({{305, -30, -101}, {305, -41, -16}, {206, -41, -16}, {206, -30, -101}}, c);  // rt support
  black.poly({{206, 30, -101}, {206, 41, -16}, {305, 41, -16}, {305, 30, -101}}, c);      // lt support
  white1.poly({{305, 41, -16}, {318, 48, 8}, {318, -48, 8}, {305, -41, -16}}, c);         // fwd lower
  white1.poly({{305, -41, -16}, {318, -48, 8}, {206, -48, 8}, {206, -41, -16}}, c);       // rt lower
  white1.poly({{206, 41, -16}, {206, 48, 8}, {318, 48, 8}, {305, 41, -16}}, c);           // lt lower
  glass.poly({{318, 48, 8}, {302, 33, 68}, {302, -33, 68}, {318, -48, 8}}, c);            // fwd upper
  glass.poly({{318, -48, 8}, {302, -33, 68}, {206, -33, 68}, {206, -48, 8}}, c);          // rt upper
  glass.poly({{206, 48, 8}, {206, 33, 68}, {302, 33, 68}, {318, 48, 8}}, c);              // lt upper
  // the overhead's front strip between the windscreen and the rangefinder
  yellow.poly({{302, 33, 68}, {275, 33, 68}, {275, -33, 68}, {302, -33, 68}}, c);
  add(cab, kYellow, yellow);
  add(cab, kBlack, black);
  add(cab, kWhite1, white1);
  add(cab, kGlass, glass);
}

void build_eye(Part& eye) {
  const V3 c(295, 0, 84);
  MeshBuilder red, black;
  red.poly({{322, 33, 95}, {322, 33, 101}, {322, -33, 101}, {322, -33, 95}}, c);  // fwd upper
  red.poly({{302, 33, 68}, {322, 33, 95}, {322, -33, 95}, {302, -33, 68}}, c);    // fwd lower
  red.poly({{302, -33, 68}, {322, -33, 95}, {322, -33, 101}, {275, -33, 101}, {275, -33, 68}}, c);
  red.poly({{302, 33, 68}, {275, 33, 68}, {275, 33, 101}, {322, 33, 101}, {322, 33, 95}}, c);
  red.poly({{275, 33, 101}, {275, 33, 68}, {275, -33, 68}, {275, -33, 101}}, c);      // aft
  black.poly({{322, 33, 101}, {275, 33, 101}, {275, -33, 101}, {322, -33, 101}}, c);  // top
  add(eye, kRed, red);
  add(eye, kBlack, black);
}

// The hydraulics housing of one leg (conwalk.c): the housing box with its chamfered front, the high
// box on top, and the two spars that guide the horizontal (d2) actuator. `s` mirrors y.
void build_housing(Part& h) {
  MeshBuilder green, blue;
  const V3 cb(0, 0, -4);
  green.poly({{-38, -25, 38}, {-38, -25, -46}, {38, -25, -46}, {38, -25, -13}, {20, -25, 38}}, cb);  // rt side
  green.poly({{20, 25, 38}, {38, 25, -13}, {38, 25, -46}, {-38, 25, -46}, {-38, 25, 38}}, cb);       // lt side
  green.poly({{20, -25, 38}, {20, 25, 38}, {-38, 25, 38}, {-38, -25, 38}}, cb);                      // top
  green.poly({{-38, 25, -46}, {-38, -25, -46}, {-38, -25, 38}, {-38, 25, 38}}, cb);                  // back
  green.poly({{20, 25, 38}, {20, -25, 38}, {38, -25, -13}, {38, 25, -13}}, cb);                      // chamfer
  green.poly({{38, -25, -13}, {38, -25, -46}, {38, 25, -46}, {38, 25, -13}}, cb);                    // front
  green.poly({{38, 25, -46}, {38, -25, -46}, {-38, -25, -46}, {-38, 25, -46}}, cb);                  // bottom
  const V3 ch(0, 0, 63);
  green.poly({{8, 25, 88}, {8, -25, 88}, {10, -25, 38}, {10, 25, 38}}, ch);
  green.poly({{-8, -25, 88}, {-8, 25, 88}, {-10, 25, 38}, {-10, -25, 38}}, ch);
  green.poly({{8, -25, 88}, {-8, -25, 88}, {-10, -25, 38}, {10, -25, 38}}, ch);
  green.poly({{-8, 25, 88}, {8, 25, 88}, {10, 25, 38}, {-10, 25, 38}}, ch);
  green.poly({{-8, -25, 88}, {8, -25, 88}, {8, 25, 88}, {-8, 25, 88}}, ch);
  for (int side : {-1, 1}) {
    const double y0 = 13 * side, y1 = 25 * side;
    const V3 cs(58, 19 * side, -25);
    green.poly({{79, y0, -20}, {79, y1, -20}, {79, y1, -30}, {79, y0, -30}}, cs);  // spar front
    blue.poly({{79, y0, -20}, {38, y0, -19}, {38, y1, -19}, {79, y1, -20}}, cs);   // spar top
    green.poly({{38, y0, -32}, {79, y0, -30}, {79, y1, -30}, {38, y1, -32}}, cs);  // spar bottom
    green.poly({{38, y1, -32}, {79, y1, -30}, {79, y1, -20}, {38, y1, -19}}, cs);  // outer
    green.poly({{79, y0, -30}, {38, y0, -32}, {38, y0, -19}, {79, y0, -20}}, cs);  // inner
  }
  add(h, kHousing, green);
  add(h, kSparTop, blue);
}

unsigned build_unit_box() {
  MeshBuilder m;
  const V3 c(0.5, 0, 0);
  V3 p[8];
  for (int i = 0; i < 8; ++i) p[i] = V3((i & 1) ? 1.0 : 0.0, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
  m.quad_m(p[0], p[1], p[3], p[2], c);
  m.quad_m(p[4], p[5], p[7], p[6], c);
  m.quad_m(p[0], p[1], p[5], p[4], c);
  m.quad_m(p[2], p[3], p[7], p[6], c);
  m.quad_m(p[0], p[2], p[6], p[4], c);
  m.quad_m(p[1], p[3], p[7], p[5], c);
  return compile(m);
}

unsigned build_cylinder(int n) {
  const unsigned l = glGenLists(1);
  glNewList(l, GL_COMPILE);
  glBegin(GL_QUAD_STRIP);
  for (int i = 0; i <= n; ++i) {
    const double a = 2 * M_PI * i / n;
    glNormal3d(std::cos(a), std::sin(a), 0);
    glVertex3d(std::cos(a), std::sin(a), 1);
    glVertex3d(std::cos(a), std::sin(a), 0);
  }
  glEnd();
  for (int cap = 0; cap < 2; ++cap) {
    glBegin(GL_TRIANGLE_FAN);
    glNormal3d(0, 0, cap ? 1 : -1);
    glVertex3d(0, 0, cap);
    for (int i = 0; i <= n; ++i) {
      const double a = 2 * M_PI * (cap ? i : n - i) / n;
      glVertex3d(std::cos(a), std::sin(a), cap);
    }
    glEnd();
  }
  glEndList();
  return l;
}

unsigned build_disc(int n, double inner) {
  const unsigned l = glGenLists(1);
  glNewList(l, GL_COMPILE);
  glNormal3d(0, 0, 1);
  if (inner <= 0) {
    glBegin(GL_TRIANGLE_FAN);
    glVertex3d(0, 0, 0);
    for (int i = 0; i <= n; ++i) glVertex3d(std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0);
  } else {
    glBegin(GL_QUAD_STRIP);
    for (int i = 0; i <= n; ++i) {
      const double a = 2 * M_PI * i / n;
      glVertex3d(std::cos(a), std::sin(a), 0);
      glVertex3d(inner * std::cos(a), inner * std::sin(a), 0);
    }
  }
  glEnd();
  glEndList();
  return l;
}
}  // namespace

void VehicleGeometry::build() {
  build_body(body);
  build_cab(cab);
  build_eye(eye);
  build_housing(housing_left);
  build_housing(housing_right);
  unit_box = build_unit_box();
  unit_cylinder = build_cylinder(20);
  unit_disc = build_disc(24, 0.0);
  ring = build_disc(24, 0.72);
}

void Ground::build(double h, const unsigned char a[3], const unsigned char b[3]) {
  half = h;
  constexpr int N = 64;  // texels per 2 m: one texture tile is 2 x 2 squares
  std::vector<unsigned char> img(size_t(N) * N * 3);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const unsigned char* c = ((i < N / 2) == (j < N / 2)) ? a : b;
      std::copy(c, c + 3, img.begin() + (size_t(j) * N + i) * 3);
    }
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  int n = N, level = 0;
  while (true) {
    glTexImage2D(GL_TEXTURE_2D, level, GL_RGB, n, n, 0, GL_RGB, GL_UNSIGNED_BYTE, img.data());
    if (n == 1) break;
    const int m = n / 2;
    std::vector<unsigned char> next(size_t(m) * m * 3);
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i)
        for (int k = 0; k < 3; ++k) {
          const int s = img[((2 * j) * n + 2 * i) * 3 + k] + img[((2 * j) * n + 2 * i + 1) * 3 + k] +
                        img[((2 * j + 1) * n + 2 * i) * 3 + k] + img[((2 * j + 1) * n + 2 * i + 1) * 3 + k];
          next[(size_t(j) * m + i) * 3 + k] = static_cast<unsigned char>((s + 2) / 4);
        }
    img.swap(next);
    n = m;
    ++level;
  }
  glBindTexture(GL_TEXTURE_2D, 0);
}

void Ground::draw(double cx, double cy) const {
  // whole pairs of squares: the pattern stays fixed in the earth frame
  const double ox = 2.0 * std::floor(cx / 2.0), oy = 2.0 * std::floor(cy / 2.0);
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  glColor3f(1, 1, 1);
  glNormal3d(0, 0, 1);
  // a grid of patches keeps the texture coordinates small and the clipping cheap
  const int P = 7;
  const double step = 2.0 * half / P;
  glBegin(GL_QUADS);
  for (int j = 0; j < P; ++j)
    for (int i = 0; i < P; ++i) {
      const double x0 = -half + i * step, y0 = -half + j * step, x1 = x0 + step, y1 = y0 + step;
      glTexCoord2d(x0 / 2, y0 / 2);
      glVertex3d(ox + x0, oy + y0, 0);
      glTexCoord2d(x1 / 2, y0 / 2);
      glVertex3d(ox + x1, oy + y0, 0);
      glTexCoord2d(x1 / 2, y1 / 2);
      glVertex3d(ox + x1, oy + y1, 0);
      glTexCoord2d(x0 / 2, y1 / 2);
      glVertex3d(ox + x0, oy + y1, 0);
    }
  glEnd();
  glDisable(GL_TEXTURE_2D);
}

}  // namespace asv::render
