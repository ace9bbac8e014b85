# asv_common: scenario files, trace format, LCM glue shared by the nodes (may do I/O; no walking logic).
file(GLOB ASV_COMMON_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# lcm's CMake config names its library `lcm`; give it the namespaced name used below.
if(NOT TARGET lcm::lcm AND TARGET lcm)
  add_library(lcm::lcm ALIAS lcm)
endif()
add_library(asv_common STATIC ${ASV_COMMON_SRC})
target_include_directories(asv_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(asv_common PUBLIC asv_core asv_lcmtypes lcm::lcm nlohmann_json::nlohmann_json CLI11::CLI11)
# scenario.cpp: SHA-256 of scenario files (OpenSSL EVP)
find_package(OpenSSL REQUIRED)
target_link_libraries(asv_common PUBLIC OpenSSL::Crypto)
# version.cpp: the git version of the source tree (--version, run metadata), written at build time
# into a header that changes only when the version does (only version.cpp includes it).
set(_vdir ${CMAKE_BINARY_DIR}/generated)
add_custom_target(asv_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${_vdir}/asv_version.hpp -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${_vdir}/asv_version.hpp
  COMMENT "" VERBATIM)
add_dependencies(asv_common asv_version)
target_include_directories(asv_common PRIVATE ${_vdir})
# terrain_file.cpp: heightfield files of the scenario key "terrain" (PNG through libpng)
find_package(PNG REQUIRED)
target_link_libraries(asv_common PUBLIC PNG::PNG)
