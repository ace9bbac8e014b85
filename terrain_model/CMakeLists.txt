# Terrain-model node (library) and, later, the asv_terrain_model process.
add_library(asv_terrain_node STATIC src/terrain_node.cpp)
target_include_directories(asv_terrain_node PUBLIC include)
target_link_libraries(asv_terrain_node PUBLIC asv_common)
add_executable(asv_terrain_model main.cpp)
target_link_libraries(asv_terrain_model PRIVATE asv_terrain_node)
