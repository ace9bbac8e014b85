# asv_core: the pure algorithm library (C++17 + Eigen only: no LCM, no I/O, no clocks, no globals).
# One file per thesis module; see docs/architecture.md for the map.
file(GLOB ASV_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(asv_core STATIC ${ASV_CORE_SRC})
target_include_directories(asv_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(asv_core PUBLIC Eigen3::Eigen)
set_target_properties(asv_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# asv_dynamics_tool: the dynamics model's numbers as text, for the checks against Pinocchio (docs/dynamics.md)
add_executable(asv_dynamics_tool ${CMAKE_CURRENT_SOURCE_DIR}/tools/dynamics_tool.cpp)
target_link_libraries(asv_dynamics_tool PRIVATE asv_core)
