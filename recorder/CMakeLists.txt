# Recorder node: the trace CSV, the lossless LCM event log, the run summary and the run metadata.
add_library(asv_recorder_node STATIC src/trace_writer.cpp src/run_summary.cpp src/recorder_node.cpp
            src/run_metadata.cpp src/held_state.cpp src/trace_flush.cpp src/recording_health.cpp
            src/dyn_group.cpp)
target_include_directories(asv_recorder_node PUBLIC include)
find_package(Threads REQUIRED)  # the trace is formatted on a second thread
target_link_libraries(asv_recorder_node PUBLIC asv_common Threads::Threads)
add_executable(asv_recorder main.cpp)
target_link_libraries(asv_recorder PRIVATE asv_recorder_node asv_legbus_transport)
