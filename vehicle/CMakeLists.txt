# The simulated vehicle (docs/vehicle.md): VehicleNode (library, used in-process by asv_sim) and the
# asv_vehicle process. Its tests: tests/CMakeLists.txt.
# The physical plant in MuJoCo (docs/dynamics.md), on the model file models/asv.xml.
add_library(asv_mujoco_plant STATIC src/mujoco_plant.cpp src/mujoco_terrain.cpp)
target_include_directories(asv_mujoco_plant PUBLIC include)
target_link_libraries(asv_mujoco_plant PUBLIC asv_core asv_lcmtypes PRIVATE mujoco::mujoco)
target_compile_definitions(asv_mujoco_plant PRIVATE ASV_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
add_library(asv_vehicle_node STATIC src/vehicle_node.cpp src/vehicle_dynamics_loads.cpp src/ground_contact.cpp)
target_include_directories(asv_vehicle_node PUBLIC include)
target_link_libraries(asv_vehicle_node PUBLIC asv_common asv_legbus_nodes asv_legbus_transport asv_mujoco_plant)
add_executable(asv_vehicle main.cpp)
target_link_libraries(asv_vehicle PRIVATE asv_vehicle_node)
# the model file's check tool: the core's pantograph foot (forward_kinematics) and joint limits, for the tests of
# models/ (tests/e2e/test_model_file.py)
add_executable(asv_model_tool tools/model_tool.cpp)
target_link_libraries(asv_model_tool PRIVATE asv_core)
