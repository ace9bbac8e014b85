# asv_sim: every node in one process, in lockstep, deterministically.
add_executable(asv_sim asv_sim.cpp leg_bus_engine.cpp)
target_link_libraries(asv_sim PRIVATE asv_supervisor_node asv_leg_node asv_terrain_node asv_recorder_node asv_vehicle_node)
