# Message types (package asv): C++, Python and Java bindings, and a jar for lcm-spy.
# lcm_wrap_types reads the .lcm files at configure time; CONFIGURE_DEPENDS makes the build
# re-configure by itself when one is added, removed or edited.
file(GLOB ASV_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ASV_LCM_FILES})

set(_gen ${CMAKE_BINARY_DIR}/lcmgen)
lcm_wrap_types(
  CPP_HEADERS ASV_LCM_CPP CPP11
  PYTHON_SOURCES ASV_LCM_PY
  JAVA_SOURCES ASV_LCM_JAVA
  DESTINATION ${_gen}
  ${ASV_LCM_FILES})

lcm_add_library(asv_lcmtypes CPP ${ASV_LCM_CPP})
target_include_directories(asv_lcmtypes INTERFACE ${_gen})
add_custom_target(asv_lcmtypes_py ALL DEPENDS ${ASV_LCM_PY})

if(Java_FOUND)
  include(UseJava)
  add_jar(asv_lcmtypes_jar ${ASV_LCM_JAVA} INCLUDE_JARS lcm-java OUTPUT_NAME asv_types
          OUTPUT_DIR ${CMAKE_BINARY_DIR}/java)
endif()
