# The leg bus between each leg controller and its actuator board (docs/legbus.md).
#   include/   asv_legbus_frame: the classic CAN frame every part shares (header only)
#   protocol/  asv_legbus: the pure frame layer (DBC codec generated at build time, AUTOSAR E2E profile 2,
#              CANopen identifiers and payloads, the bus timing model); no sockets, no clocks
#   nodes/     asv_legbus_nodes: the actuator board and the leg controller's port as pure state machines
#   transport/ asv_legbus_transport: the buses (inproc on the engine's dispatcher, python-can's
#              udp_multicast wire format, raw SocketCAN where the kernel has it) and the arbiter
add_library(asv_legbus_frame INTERFACE)
target_include_directories(asv_legbus_frame INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

foreach(part protocol transport nodes)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
