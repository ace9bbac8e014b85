# asv_legbus: the leg bus's frame layer (docs/legbus.md). The codec is generated at build time from
# legbus/asv_legbus.dbc (codec.cmake); the rest is hand-written C++ with no sockets, clocks or LCM:
#   include/asv/legbus/codec.hpp    setpoint / feedback / load frames <-> physical values (clamped and counted)
#   include/asv/legbus/e2e.hpp      AUTOSAR E2E profile 2: CRC-8H2F, the data ID table, the receive state machine
#   include/asv/legbus/canopen.hpp  CiA 301 identifiers, NMT, SYNC, EMCY, heartbeat builders and strict parsers
#   include/asv/legbus/timing.hpp   the bus timing model: load and worst-case response times (Davis et al. 2007)
#   tools/                          asv_legbus_timing (the timing table), asv_legbus_vectors (codec test vectors)
enable_language(C)
include(${CMAKE_CURRENT_SOURCE_DIR}/codec.cmake)
asv_legbus_library(asv_legbus ${PROJECT_SOURCE_DIR}/legbus/asv_legbus.dbc ${CMAKE_BINARY_DIR}/legbus_codec)

add_executable(asv_legbus_timing tools/asv_legbus_timing.cpp)
target_link_libraries(asv_legbus_timing PRIVATE asv_legbus CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(asv_legbus_vectors tools/asv_legbus_vectors.cpp)
target_link_libraries(asv_legbus_vectors PRIVATE asv_legbus)
