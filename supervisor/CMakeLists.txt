# Supervisor node (library, used in-process by asv_sim) and, later, the asv_supervisor process.
add_library(asv_supervisor_node STATIC src/supervisor_node.cpp src/supervisor_rebuild.cpp src/supervisor_ack_gap.cpp
                                       src/supervisor_input.cpp src/supervisor_dynamics.cpp src/supervisor_auth.cpp
                                       src/supervisor_terrain.cpp)
target_include_directories(asv_supervisor_node PUBLIC include)
target_link_libraries(asv_supervisor_node PUBLIC asv_common asv_legbus asv_legbus_transport)
add_executable(asv_supervisor main.cpp)
target_link_libraries(asv_supervisor PRIVATE asv_supervisor_node)
