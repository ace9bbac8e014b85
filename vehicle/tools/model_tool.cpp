// asv_model_tool: the core's leg kinematics as numbers, for the model file's tests (docs/dynamics.md).
//   asv_model_tool fk      reads lines "LEG D1 D2 THETA" on stdin, writes "X Y Z" (body frame, forward_kinematics)
//   asv_model_tool limits  writes "LEG D1MIN D1MAX D2MIN D2MAX THMIN THMAX" (joint_limits over the full volumes)
// Numbers in %.17g (round trip). Exit 2 on a bad line or command, naming it.
#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>

#include "asv/leg_kinematics.hpp"

int main(int argc, char** argv) {
  if (argc != 2 || (std::strcmp(argv[1], "fk") != 0 && std::strcmp(argv[1], "limits") != 0)) {
    std::fprintf(stderr, "usage: asv_model_tool fk|limits\n");
    return 2;
  }
  if (std::strcmp(argv[1], "limits") == 0) {
    for (int leg = 1; leg <= asv::kNumLegs; ++leg) {
      const asv::JointLimits& l = asv::joint_limits(leg);
      std::printf("%d %.17g %.17g %.17g %.17g %.17g %.17g\n", leg, l.d1.min, l.d1.max, l.d2.min, l.d2.max, l.theta.min,
                  l.theta.max);
    }
    return 0;
  }
  std::string line;
  int n = 0;
  while (std::getline(std::cin, line)) {
    ++n;
    if (line.empty()) continue;
    std::istringstream in(line);
    int leg = 0;
    asv::JointValues q;
    if (!(in >> leg >> q.d1 >> q.d2 >> q.theta) || leg < 1 || leg > asv::kNumLegs) {
      std::fprintf(stderr, "asv_model_tool: line %d: '%s' is not 'LEG(1..6) D1 D2 THETA'\n", n, line.c_str());
      return 2;
    }
    const asv::Vec3 p = asv::forward_kinematics(leg, q);
    std::printf("%.17g %.17g %.17g\n", p.x(), p.y(), p.z());
  }
  return 0;
}
