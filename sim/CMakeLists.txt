# asv_sim: every node in one process over memq://, in lockstep, deterministically.
set(_vdir ${CMAKE_BINARY_DIR}/generated)
add_custom_target(asv_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${_vdir}/asv_version.hpp -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${_vdir}/asv_version.hpp
  COMMENT "" VERBATIM)
add_executable(asv_sim asv_sim.cpp)
add_dependencies(asv_sim asv_version)
target_include_directories(asv_sim PRIVATE ${_vdir})
target_link_libraries(asv_sim PRIVATE asv_supervisor_node asv_leg_node asv_terrain_node asv_recorder_node asv_vehicle_node)
