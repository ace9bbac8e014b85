# asv_sim: every node in one process, in lockstep, deterministically.
# The metrics sink (--metrics): the figures of an experiment's run, computed from the messages (docs/reproduction.md).
add_library(asv_metrics_sink STATIC src/metrics_sink.cpp)
target_include_directories(asv_metrics_sink PUBLIC include)
target_link_libraries(asv_metrics_sink PUBLIC asv_common)
# The simulator's leg bus (docs/legbus.md "In the simulator"): the inproc buses, their SYNC producers, the endpoints.
add_library(asv_sim_leg_bus STATIC src/leg_bus_engine.cpp)
target_include_directories(asv_sim_leg_bus PUBLIC include)
target_link_libraries(asv_sim_leg_bus PUBLIC asv_leg_node asv_vehicle_node asv_supervisor_node asv_recorder_node)
add_executable(asv_sim asv_sim.cpp)
target_link_libraries(asv_sim PRIVATE asv_supervisor_node asv_leg_node asv_terrain_node asv_recorder_node asv_vehicle_node
                      asv_metrics_sink asv_sim_leg_bus)
# A scenario's kill of the supervisor, in process (docs/fault_tolerance.md "Supervisor restart").
add_library(asv_sim_supervisor_restart STATIC src/sim_supervisor_restart.cpp)
target_include_directories(asv_sim_supervisor_restart PUBLIC include)
target_link_libraries(asv_sim_supervisor_restart PUBLIC asv_leg_node asv_supervisor_node)
target_link_libraries(asv_sim PRIVATE asv_sim_supervisor_restart)
