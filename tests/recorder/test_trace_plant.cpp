// The trace's plant group (docs/trace_format.md "The plant group"): its columns and their text.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "asv/trace_writer.hpp"

namespace asv {
namespace {

TEST(TracePlantGroup, ColumnsAndText) {
  EXPECT_EQ(plant_header(), ",plant_x,plant_y,plant_z,plant_roll,plant_pitch,plant_yaw,plant_max_slip,plant_tipped");
  plant_state_t p{};
  p.position[0] = 1.5, p.position[1] = -0.25, p.position[2] = 1.597;
  p.euler[0] = 0.001, p.euler[1] = -0.002, p.euler[2] = 3.5;
  p.max_slip = 0.0012;
  p.tipped = true;
  std::string row;
  append_plant_columns(row, p);
  EXPECT_EQ(row, ",1.5,-0.25,1.597,0.001,-0.002,3.5,0.0012,1");
}

TEST(TracePlantGroup, WrittenLastInEveryRow) {
  const std::string path = ::testing::TempDir() + "/plant_trace.csv";
  {
    TraceWriter w(path, false, false, true);
    body_state_t b{};
    b.tick = 1;
    b.t = 0.01;
    std::array<leg_state_t, 6> legs{};
    plant_state_t p{};
    p.position[2] = 1.6;
    w.write(b, legs, nullptr, nullptr, &p);
    w.close();
  }
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header, trace_header().substr(0, trace_header().size() - 1) + plant_header());
  EXPECT_NE(row.find(",0,0,1.6,0,0,0,0,0"), std::string::npos) << row;
  EXPECT_EQ(row.substr(row.size() - 18), ",0,0,1.6,0,0,0,0,0");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace asv
