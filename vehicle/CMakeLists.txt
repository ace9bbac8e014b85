# The simulated vehicle (docs/vehicle.md): VehicleNode (library, used in-process by asv_sim) and the
# asv_vehicle process. Its tests: tests/CMakeLists.txt.
add_library(asv_vehicle_node STATIC src/vehicle_node.cpp)
target_include_directories(asv_vehicle_node PUBLIC include)
target_link_libraries(asv_vehicle_node PUBLIC asv_common asv_legbus_nodes asv_legbus_transport)
add_executable(asv_vehicle main.cpp)
target_link_libraries(asv_vehicle PRIVATE asv_vehicle_node)

