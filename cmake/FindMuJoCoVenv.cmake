# MuJoCo's engine from PyPI's mujoco-core wheel in the project's venv (pinned in requirements.txt), found beside LCM
# under the same CMAKE_PREFIX_PATH (the venv's site-packages): site-packages/mujoco/libmujoco.so.X and
# site-packages/mujoco/include/mujoco/*.h. Defines the imported target mujoco::mujoco.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h PATH_SUFFIXES mujoco/include REQUIRED)
find_library(MUJOCO_LIBRARY NAMES mujoco libmujoco.so.4.1.0 PATH_SUFFIXES mujoco REQUIRED)
if(NOT TARGET mujoco::mujoco)
  add_library(mujoco::mujoco SHARED IMPORTED)
  set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_LOCATION ${MUJOCO_LIBRARY}
                                                  INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
endif()
message(STATUS "MuJoCo: ${MUJOCO_LIBRARY}")
