# Every C++ test of the project (GoogleTest), built here: one executable per folder of tests/, each
# test registered with ctest by gtest_discover_tests (./asv test runs them; --fast skips those
# labelled `slow` and the default skips `heavy`: give a folder's tests a label with LABELS).
#   tests/core      asv_core_tests      the pure library (tests/core mirrors core/)
#   tests/common    asv_common_tests    the common layer: scenario files, JSON positions, tick assembly
#   tests/nodes     asv_node_tests      the nodes over memq:// (in-process LCM)
#   tests/recorder  asv_recorder_tests  trace rows and the run metadata
#   tests/sim       asv_sim_tests       the metrics sink of asv_sim --metrics (docs/reproduction.md)
#   tests/vehicle   asv_vehicle_tests   the simulated vehicle with the other nodes over memq://
#   tests/plant     asv_plant_tests     the physical plant in MuJoCo (docs/dynamics.md)
#   tests/display   asv_display_tests   the renderer (OSMesa)
#   tests/legbus    asv_legbus_tests    the leg bus's frame layer (codec, E2E, CANopen, timing)
#   tests/legbus_transport asv_legbus_transport_tests  the leg bus's transports
#   tests/legbus_nodes asv_legbus_nodes_tests  the actuator board and the leg controller's port
include(GoogleTest)

# asv_add_tests(NAME DIR LIBS lib... [LABELS label...])
function(asv_add_tests name dir)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  # the repository, for tests that read its files (__FILE__ may be relative, e.g. under ccache's base_dir)
  target_compile_definitions(${name} PRIVATE ASV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(T_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "${T_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
  endif()
endfunction()

asv_add_tests(asv_core_tests core LIBS asv_core)
asv_add_tests(asv_common_tests common LIBS asv_common)
asv_add_tests(asv_node_tests nodes LIBS asv_supervisor_node asv_leg_node asv_terrain_node asv_recorder_node
              asv_vehicle_node asv_sim_leg_bus)
asv_add_tests(asv_recorder_tests recorder LIBS asv_recorder_node)
asv_add_tests(asv_sim_tests sim LIBS asv_metrics_sink)
asv_add_tests(asv_vehicle_tests vehicle LIBS asv_vehicle_node asv_supervisor_node asv_leg_node asv_recorder_node)
asv_add_tests(asv_plant_tests plant LIBS asv_mujoco_plant asv_core)
asv_add_tests(asv_display_tests display LIBS asv_render)
asv_add_tests(asv_legbus_tests legbus LIBS asv_legbus)
asv_add_tests(asv_legbus_transport_tests legbus_transport LIBS asv_legbus_transport)
asv_add_tests(asv_legbus_nodes_tests legbus_nodes LIBS asv_legbus_nodes)
