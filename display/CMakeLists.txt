# Display: the ASV rendered off-screen with OSMesa, with the thesis's control and status
# panels; live over LCM, from logs, to PNG / MP4. See docs/display.md.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(Freetype REQUIRED)
find_package(PNG REQUIRED)

add_library(asv_render STATIC
  src/camera.cpp src/geometry.cpp src/text.cpp src/image_io.cpp src/renderer.cpp src/panels.cpp
  src/scene_state.cpp src/terrain_scene.cpp src/terrain_draw.cpp)
target_include_directories(asv_render PUBLIC include)
target_link_libraries(asv_render PUBLIC asv_common PkgConfig::OSMESA Freetype::Freetype PNG::PNG)
target_compile_definitions(asv_render PRIVATE GL_GLEXT_PROTOTYPES)

add_executable(asv_display main.cpp)
target_link_libraries(asv_display PRIVATE asv_render)

# Tests of the renderer (tests/display): tests/CMakeLists.txt.

# The true terrain's heights on a grid (core's Terrain), for the plots' contours (tools/asvctl/plot_trace.py).
add_executable(asv_terrain_heights terrain_heights.cpp)
target_link_libraries(asv_terrain_heights PRIVATE asv_common)
