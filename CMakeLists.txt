cmake_minimum_required(VERSION 3.16)
project(asv_walker VERSION 0.1.0 LANGUAGES CXX)

# ASV Walker: the walking control stack of a six-legged vehicle (Lyman 1987) and its simulator.
# Configure through ./asv (it finds LCM in the project's venv); see README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Floating point must give the same bits on every run: no fast-math, no contraction differences.
add_compile_options(-Wall -Wextra -ffp-contract=off)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(lcm 1.5 REQUIRED CONFIG)
include(${LCM_USE_FILE})
find_package(Java 11 COMPONENTS Development)
find_package(GTest REQUIRED)
find_package(CLI11 2.1 REQUIRED CONFIG)
include(cmake/FindMuJoCoVenv.cmake)  # MuJoCo's engine from the venv's mujoco-core wheel (docs/dynamics.md)

enable_testing()

add_subdirectory(lcmtypes)
add_subdirectory(core)
add_subdirectory(common)
add_subdirectory(legbus)
add_subdirectory(supervisor)
add_subdirectory(leg_controller)
add_subdirectory(terrain_model)
add_subdirectory(recorder)
add_subdirectory(vehicle)
add_subdirectory(sim)
add_subdirectory(display)
add_subdirectory(tests)
add_subdirectory(bench)
