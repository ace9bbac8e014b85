// Static geometry of the ASV from the thesis listing (conwalk.c, constructwalker: body, cab ("head"),
// rangefinder ("eye"), the hip housings with their spars; the links are unit boxes placed per frame),
// compiled once into OpenGL display lists. Each part is a list of (colour, display list) so that the
// shadow pass can draw the same lists in one colour. Coordinates: the listing's, cm -> m.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

namespace asv::render {

struct Rgb {
  float r, g, b;
};

// A polygon soup with per-face normals, oriented outward from a centre point.
class MeshBuilder {
 public:
  // Adds a convex polygon (vertices in cm, listing order). The face is oriented so that its normal
  // points away from `centre` (cm).
  void poly(std::initializer_list<std::array<double, 3>> cm, const Eigen::Vector3d& centre_cm);
  void poly_m(const std::vector<Eigen::Vector3d>& m, const Eigen::Vector3d& centre_m);
  void quad_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d,
              const Eigen::Vector3d& centre_m) {
    poly_m({a, b, c, d}, centre_m);
  }
  void emit() const;  // glBegin(GL_TRIANGLES) ... glEnd()
  bool empty() const { return tris_.empty(); }

 private:
  struct Tri {
    Eigen::Vector3f n, a, b, c;
  };
  std::vector<Tri> tris_;
};

struct Part {
  struct Piece {
    Rgb colour;
    unsigned list;
  };
  std::vector<Piece> pieces;
  void draw() const;        // with colours
  void draw_shape() const;  // geometry only (shadows)
};

struct VehicleGeometry {
  Part body, cab, eye;
  Part housing_left, housing_right;  // hip housing of a left / right leg (baseplate frame after l4)
  unsigned unit_box = 0;             // [0,1] x [-0.5,0.5] x [-0.5,0.5]
  unsigned unit_cylinder = 0;        // radius 1, z 0..1, with caps
  unsigned unit_disc = 0;            // radius 1 at z = 0, facing +z
  unsigned ring = 0;                 // annulus 0.75..1 at z = 0
  void build();
};

// The checkerboard (1 m squares): one large quad with a mipmapped 2 x 2-square texture (cheap to
// draw, and the far squares blend into their mean colour instead of flickering).
struct Ground {
  unsigned texture = 0;
  double half = 70.0;  // half the side of the board [m]
  void build(double half_m, const unsigned char a[3], const unsigned char b[3]);
  void draw(double cx, double cy) const;  // the board centred near (cx, cy), fixed in the earth frame
};

}  // namespace asv::render
