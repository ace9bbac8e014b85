# Leg-controller node (library, used in-process by asv_sim) and, later, the asv_leg_controller process.
add_library(asv_leg_node STATIC src/leg_node.cpp src/leg_input.cpp src/leg_terrain.cpp src/foothold_stats.cpp)
target_include_directories(asv_leg_node PUBLIC include)
target_link_libraries(asv_leg_node PUBLIC asv_common asv_legbus_nodes asv_legbus_transport)
add_executable(asv_leg_controller main.cpp)
target_link_libraries(asv_leg_controller PRIVATE asv_leg_node)
