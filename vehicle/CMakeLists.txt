# The simulated vehicle (issue 5): VehicleNode (library, used in-process by asv_sim), the
# asv_vehicle process, and its node tests over memq://.
add_library(asv_vehicle_node STATIC src/vehicle_node.cpp)
target_include_directories(asv_vehicle_node PUBLIC include)
target_link_libraries(asv_vehicle_node PUBLIC asv_common)
add_executable(asv_vehicle main.cpp)
target_link_libraries(asv_vehicle PRIVATE asv_vehicle_node)

include(GoogleTest)
add_executable(asv_vehicle_tests ${PROJECT_SOURCE_DIR}/tests/vehicle/test_vehicle_node.cpp)
target_link_libraries(asv_vehicle_tests PRIVATE asv_vehicle_node asv_supervisor_node asv_leg_node asv_recorder_node
                      GTest::gtest_main)
gtest_discover_tests(asv_vehicle_tests DISCOVERY_TIMEOUT 30)
