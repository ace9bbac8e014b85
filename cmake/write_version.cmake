# Writes asv_version.hpp with the git commit of the source tree; rewrites it only when it changed,
# so a no-op build stays a no-op. Run at build time (see common/CMakeLists.txt).
execute_process(COMMAND git -C ${SRC} describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE _v OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0 OR _v STREQUAL "")
  set(_v "unknown")
endif()
set(_text "#pragma once\n#define ASV_GIT_VERSION \"${_v}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} _old)
endif()
if(NOT "${_old}" STREQUAL "${_text}")
  file(WRITE ${OUT} "${_text}")
endif()
