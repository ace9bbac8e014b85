# asv_legbus_nodes: the leg bus's two kinds of node as pure state machines (docs/legbus.md "The actuator side",
# "The loop"): ActuatorBoard (one leg's actuators: NMT, SYNC latch, servo, watchdog, feedback, load, heartbeat) and
# LegBusPort (a leg controller's end: setpoints, the E2E check of feedback, the actuator-fault rule, NMT recovery).
# Frames in, frames out, time as an argument: the nodes wrap them over a bus (legbus/transport).
add_library(asv_legbus_nodes STATIC src/actuator_board.cpp src/babbler.cpp src/leg_bus_port.cpp src/sync_master.cpp)
target_include_directories(asv_legbus_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(asv_legbus_nodes PUBLIC asv_legbus asv_core asv_legbus_transport)
