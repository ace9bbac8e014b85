# GoogleTest for the pure library (tests/core mirrors core/) and the common layer.
include(GoogleTest)
file(GLOB ASV_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(asv_core_tests ${ASV_CORE_TESTS})
target_link_libraries(asv_core_tests PRIVATE asv_core GTest::gtest_main)
gtest_discover_tests(asv_core_tests DISCOVERY_TIMEOUT 30)

file(GLOB ASV_COMMON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
if(ASV_COMMON_TESTS)
  add_executable(asv_common_tests ${ASV_COMMON_TESTS})
  target_link_libraries(asv_common_tests PRIVATE asv_common GTest::gtest_main)
  target_compile_definitions(asv_common_tests PRIVATE ASV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(asv_common_tests DISCOVERY_TIMEOUT 30)
endif()

# The nodes over memq:// (in-process LCM)
file(GLOB ASV_NODE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nodes/*.cpp)
add_executable(asv_node_tests ${ASV_NODE_TESTS})
target_link_libraries(asv_node_tests PRIVATE asv_supervisor_node asv_leg_node asv_terrain_node asv_recorder_node
                      GTest::gtest_main)
gtest_discover_tests(asv_node_tests DISCOVERY_TIMEOUT 30)
