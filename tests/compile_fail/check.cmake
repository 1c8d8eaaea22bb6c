# Compiles SOURCE and expects the compilation to fail with the message that the first line of
# SOURCE names after "// EXPECT: " (a regular expression); "// EXPECT: COMPILES" marks a
# control that must compile.
file(STRINGS ${SOURCE} _first LIMIT_COUNT 1)
string(REGEX REPLACE "^// EXPECT: " "" _expect "${_first}")
if(_expect STREQUAL _first)
  message(FATAL_ERROR "${SOURCE}: first line must be '// EXPECT: <regex>'")
endif()
execute_process(COMMAND ${COMPILER} -std=c++20 -fsyntax-only -I${INCLUDE_DIR} ${SOURCE}
                RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _err)
if(_expect STREQUAL "COMPILES")
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${SOURCE} must compile (it is the control), but:\n${_err}")
  endif()
  message(STATUS "compiled, as the control must")
  return()
endif()
if(_rc EQUAL 0)
  message(FATAL_ERROR "${SOURCE} compiled, but it must not")
endif()
if(NOT "${_out}${_err}" MATCHES "${_expect}")
  message(FATAL_ERROR "${SOURCE} failed to compile, but without the expected message '${_expect}':\n${_err}")
endif()
message(STATUS "failed to compile as expected: ${_expect}")
