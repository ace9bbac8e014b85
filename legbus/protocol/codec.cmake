# asv_legbus_codec(NAME DBC OUTDIR): the leg bus's C codec generated from a DBC at build time
# (docs/legbus.md, "Codec"): `cantools generate_c_source` writes OUTDIR/asv_legbus.{c,h} and gen_signal_table.py
# OUTDIR/asv_legbus_signals.hpp (scale, offset, range of every signal); both are compiled into the static library
# NAME. cantools comes from the project's venv, found like LCM's tools: CMAKE_PREFIX_PATH is the venv's
# site-packages (./asv configures it so), the venv's python is three levels up. A test builds a second codec from a
# modified DBC with this same function.
set(ASV_LEGBUS_PROTOCOL_DIR ${CMAKE_CURRENT_LIST_DIR})

function(asv_legbus_find_python out)
  set(hints)
  foreach(p ${CMAKE_PREFIX_PATH})
    get_filename_component(venv "${p}/../../.." ABSOLUTE)
    list(APPEND hints ${venv}/bin)
  endforeach()
  find_program(ASV_VENV_PYTHON NAMES python3 python HINTS ${hints} NO_DEFAULT_PATH)
  if(NOT ASV_VENV_PYTHON)
    message(FATAL_ERROR "legbus: no python in the venv (looked in: ${hints}); configure through ./asv, which sets "
                        "CMAKE_PREFIX_PATH to the venv's site-packages, or pass -DASV_VENV_PYTHON=/path/to/venv/bin/python")
  endif()
  execute_process(COMMAND ${ASV_VENV_PYTHON} -c "import cantools; print(cantools.__version__)"
                  OUTPUT_VARIABLE ver RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "legbus: ${ASV_VENV_PYTHON} cannot import cantools (pinned in requirements.txt)")
  endif()
  set(${out} ${ASV_VENV_PYTHON} PARENT_SCOPE)
endfunction()

function(asv_legbus_codec name dbc outdir)
  asv_legbus_find_python(py)
  set(gen ${ASV_LEGBUS_PROTOCOL_DIR}/tools/gen_signal_table.py)
  add_custom_command(
    OUTPUT ${outdir}/asv_legbus.c ${outdir}/asv_legbus.h ${outdir}/asv_legbus_signals.hpp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${outdir}
    COMMAND ${py} -m cantools generate_c_source ${dbc} --database-name asv_legbus -o ${outdir}
    COMMAND ${py} ${gen} ${dbc} ${outdir}/asv_legbus_signals.hpp
    DEPENDS ${dbc} ${gen}
    COMMENT "cantools generate_c_source ${dbc}"
    VERBATIM)
  add_library(${name} STATIC ${outdir}/asv_legbus.c)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${name} PUBLIC ${outdir})
endfunction()

# asv_legbus_library(NAME DBC OUTDIR): the codec of DBC plus the frame layer (codec wrappers, E2E, CANopen, timing)
function(asv_legbus_library name dbc outdir)
  asv_legbus_codec(${name}_codec ${dbc} ${outdir})
  file(GLOB srcs CONFIGURE_DEPENDS ${ASV_LEGBUS_PROTOCOL_DIR}/src/*.cpp)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${ASV_LEGBUS_PROTOCOL_DIR}/include)
  target_link_libraries(${name} PUBLIC asv_legbus_frame PRIVATE ${name}_codec)
endfunction()
