# asv_legbus_transport: the leg bus's transports (docs/legbus-transports.md) -- the Bus interface and
# its bus specs, the inproc bus on the engine's dispatcher (simulated time, CAN arbitration), the udp
# bus in python-can's udp_multicast wire format, raw SocketCAN where <linux/can.h> exists -- and the
# programs asv_can_arbiter (a udp bus with the timing of a real one) and asv_can_peer (a node for
# tests and benchmarks: sends, receives, counts).
add_library(asv_legbus_transport STATIC
  src/bus.cpp src/bus_spec.cpp src/udp_wire.cpp src/udp_bus.cpp src/socketcan_bus.cpp src/inproc_bus.cpp
  src/arbiter.cpp src/leg_bus_plan.cpp)
target_include_directories(asv_legbus_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# asv_common: asv::InprocTransport (the engine's dispatcher), --version, the stop signals
target_link_libraries(asv_legbus_transport PUBLIC asv_legbus_frame asv_legbus asv_common)

add_executable(asv_can_arbiter arbiter_main.cpp)
# asv_legbus_nodes: SyncMaster, the SYNC producer of --sync
target_link_libraries(asv_can_arbiter PRIVATE asv_legbus_transport asv_legbus_nodes)
add_executable(asv_can_peer peer_main.cpp)
target_link_libraries(asv_can_peer PRIVATE asv_legbus_transport)
