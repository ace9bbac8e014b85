// asv_dynamics_tool: prints the dynamics model's numbers for checks against other implementations (tests/e2e/
// test_dynamics.py compares them with Pinocchio; docs/dynamics.md "Checks"). Text in, text out, no LCM:
//
//   asv_dynamics_tool names            the ASV tree's moving joints in velocity order (after the 6 base entries)
//   asv_dynamics_tool asv  < SAMPLES   the ASV tree (model_table.hpp)
//   asv_dynamics_tool tree < TREE      a tree given on stdin, then its samples
//
// TREE: a line "links N", then N lines "name parent kind px py pz r00 r01 r02 r10 r11 r12 r20 r21 r22 ax ay az mass
// cx cy cz ixx ixy ixz iyy iyz izz" (kind: root for link 0, fixed, revolute, prismatic; r: the placement's rotation,
// row-major). SAMPLES: one line per sample "x y z qx qy qz qw joints... v... a..." (the base position, its attitude as
// a unit quaternion, the moving joints, then nv velocities and nv accelerations in the order of rigid_tree.hpp).
// Output per sample: "tau" and nv numbers (inverse dynamics with gravity (0, 0, -9.80665)), then "M" and nv*nv
// numbers (row-major), shortest round-trip form.
#include <Eigen/Dense>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "asv/constants.hpp"
#include "asv/number_text.hpp"
#include "asv/rigid_tree.hpp"

namespace {

asv::RigidTree read_tree(std::istream& in) {
  std::string word;
  int n = 0;
  if (!(in >> word >> n) || word != "links" || n < 1) throw std::runtime_error("expected 'links N' with N >= 1");
  std::vector<asv::TreeLink> links;
  for (int i = 0; i < n; ++i) {
    asv::TreeLink l;
    std::string kind;
    double r[9], ax[3], c[3], ii[6];
    if (!(in >> l.name >> l.parent >> kind >> l.pos.x() >> l.pos.y() >> l.pos.z()))
      throw std::runtime_error("link " + std::to_string(i) + ": expected name, parent, kind and position");
    for (double& x : r) in >> x;
    for (double& x : ax) in >> x;
    in >> l.mass;
    for (double& x : c) in >> x;
    for (double& x : ii) in >> x;
    if (!in)
      throw std::runtime_error(
          "link " + std::to_string(i) + " '" + l.name +
          "': 28 fields expected (name, parent, kind, 3 position, 9 rotation, 3 axis, mass, 3 com, 6 inertia)");
    if (kind == "root" || kind == "fixed")
      l.joint = asv::TreeJoint::Fixed;
    else if (kind == "revolute")
      l.joint = asv::TreeJoint::Revolute;
    else if (kind == "prismatic")
      l.joint = asv::TreeJoint::Prismatic;
    else
      throw std::runtime_error("link " + std::to_string(i) + ": kind '" + kind +
                               "' is not one of root, fixed, revolute, prismatic");
    l.rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    l.axis = asv::Vec3(ax[0], ax[1], ax[2]);
    l.com = asv::Vec3(c[0], c[1], c[2]);
    l.inertia << ii[0], ii[1], ii[2], ii[1], ii[3], ii[4], ii[2], ii[4], ii[5];
    links.push_back(l);
  }
  return asv::RigidTree(std::move(links));
}

void put(std::string& out, double v) {
  out += ' ';
  asv::append_number(out, v);
}

int run_samples(const asv::RigidTree& tree, std::istream& in) {
  const int nj = tree.joint_count(), nv = tree.nv();
  std::string line, out;
  int count = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> x;
    double d;
    while (s >> d) x.push_back(d);
    if (x.empty()) continue;
    const std::size_t want = 7 + static_cast<std::size_t>(nj) + 2 * static_cast<std::size_t>(nv);
    if (x.size() != want) {
      std::fprintf(stderr, "asv_dynamics_tool: sample %d has %zu numbers, %zu expected (7 + %d joints + 2 x %d)\n",
                   count + 1, x.size(), want, nj, nv);
      return 2;
    }
    asv::TreeConfig q;
    q.base_position = asv::Vec3(x[0], x[1], x[2]);
    q.base_rotation = Eigen::Quaterniond(x[6], x[3], x[4], x[5]).normalized().toRotationMatrix();
    q.joints = Eigen::Map<const Eigen::VectorXd>(x.data() + 7, nj);
    const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(x.data() + 7 + nj, nv);
    const Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(x.data() + 7 + nj + nv, nv);
    const Eigen::VectorXd tau = tree.inverse_dynamics(q, v, a, asv::Vec3(0.0, 0.0, -asv::thesis::kGravity));
    out = "tau";
    for (int i = 0; i < nv; ++i) put(out, tau[i]);
    out += "\nM";
    const Eigen::MatrixXd m = tree.mass_matrix(q);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) put(out, m(i, j));
    out += '\n';
    std::fwrite(out.data(), 1, out.size(), stdout);
    ++count;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc == 2 ? argv[1] : "";
  try {
    if (mode == "names") {
      const asv::RigidTree t = asv::asv_tree();
      for (int i = 0; i < t.link_count(); ++i)
        if (t.joint_index(i) >= 0) std::printf("%s\n", t.link(i).name.c_str());
      return 0;
    }
    if (mode == "asv") return run_samples(asv::asv_tree(), std::cin);
    if (mode == "tree") {
      const asv::RigidTree t = read_tree(std::cin);
      std::string rest;
      std::getline(std::cin, rest);
      return run_samples(t, std::cin);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asv_dynamics_tool: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "usage: asv_dynamics_tool names | asv < SAMPLES | tree < TREE_AND_SAMPLES\n");
  return 2;
}
