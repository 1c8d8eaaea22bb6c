# Catch2 test names that catch_discover_tests (CTest) cannot register: a name with ';' or '['
# in it, or one that starts with "--", is split, cut or read as an option, and that test then
# never runs under ctest, silently. lfmcts_check_test_names() reads each file with a regex (no
# compiling), takes the first string literal after every TEST_CASE( / SCENARIO( /
# TEMPLATE_TEST_CASE( (and their _METHOD / _SIG / PRODUCT forms) and lists the bad ones as
# "FILE:LINE: ..." lines.
#
#   include(CheckTestNames)
#   lfmcts_check_test_names(problems ${files})   # problems: "" when every name is fine
#   lfmcts_require_good_test_names(${files})     # or: fail configuring, listing them
#
# As a script, it checks the files of FILES (a ;-list), or every *.cpp under DIR, and fails
# naming every bad one:
#   cmake -DFILES=a.cpp -P cmake/CheckTestNames.cmake
#   cmake -DDIR=tests -P cmake/CheckTestNames.cmake
#
# The first literal only (a name split over adjacent literals is checked in its first part);
# raw string literals are not read.

if(CMAKE_SCRIPT_MODE_FILE STREQUAL CMAKE_CURRENT_LIST_FILE)
  cmake_minimum_required(VERSION 3.20)  # the project's policies in script mode too
endif()

function(lfmcts_check_test_names out_var)
  set(problems "")
  set(count 0)
  foreach(file IN LISTS ARGN)
    file(READ "${file}" text)
    # Escape what CMake's lists would read as separators or brackets, so that the text can be
    # handled as one string; the placeholders are put back in the messages.
    string(REPLACE ";" "<lfmcts-semicolon>" text "${text}")
    string(REPLACE "[" "<lfmcts-lbracket>" text "${text}")
    string(REPLACE "]" "<lfmcts-rbracket>" text "${text}")
    set(line 1)
    while(TRUE)
      string(REGEX MATCH
             "(^|[^A-Za-z0-9_])((TEMPLATE_)?(PRODUCT_)?(TEST_CASE|SCENARIO)(_METHOD)?(_SIG)?)[ \t\r\n]*\\("
             match "${text}")
      if(match STREQUAL "")
        break()
      endif()
      set(macro "${CMAKE_MATCH_2}")
      string(FIND "${text}" "${match}" at)
      string(LENGTH "${match}" match_length)
      math(EXPR after "${at} + ${match_length}")
      # The line of the macro's name: newlines before it (the match may begin with one).
      string(FIND "${match}" "${macro}" macro_at)
      math(EXPR before_macro "${at} + ${macro_at}")
      string(SUBSTRING "${text}" 0 ${before_macro} prefix)
      string(REGEX MATCHALL "\n" newlines "${prefix}")
      list(LENGTH newlines n)
      math(EXPR macro_line "${line} + ${n}")
      string(SUBSTRING "${text}" ${after} -1 rest)
      # The string literal that opens the arguments (after TEST_CASE_METHOD's fixture class;
      # blanks and // comments may come before it);
      # anything else after the parenthesis (TEST_CASE(\"x\") in a string) is no test.
      string(REGEX MATCH
             "^([ \t\r\n]|//[^\n]*\n)*([A-Za-z_][A-Za-z0-9_:<> ]*,[ \t\r\n]*)?\"(([^\"\\\\]|\\\\.)*)\""
             literal "${rest}")
      if(NOT literal STREQUAL "")
        set(name "${CMAKE_MATCH_3}")
        math(EXPR count "${count} + 1")
        set(why "")
        if(name MATCHES "<lfmcts-semicolon>")
          set(why "contains ';'")
        elseif(name MATCHES "<lfmcts-lbracket>")
          set(why "contains '['")
        elseif(name MATCHES "^[ \t]*--")
          set(why "starts with '--'")
        endif()
        if(why)
          string(REPLACE "<lfmcts-semicolon>" ";" shown "${name}")
          string(REPLACE "<lfmcts-lbracket>" "[" shown "${shown}")
          string(REPLACE "<lfmcts-rbracket>" "]" shown "${shown}")
          # Indented, so that message() prints the line as it is (no wrapping).
          string(APPEND problems "  ${file}:${macro_line}: ${macro} name \"${shown}\" ${why}\n")
        endif()
      endif()
      # Go on after the macro; the consumed text's newlines move the line count on.
      string(SUBSTRING "${text}" 0 ${after} consumed)
      string(REGEX MATCHALL "\n" newlines "${consumed}")
      list(LENGTH newlines n)
      math(EXPR line "${line} + ${n}")
      set(text "${rest}")
    endwhile()
  endforeach()
  set(${out_var} "${problems}" PARENT_SCOPE)
  set(${out_var}_COUNT ${count} PARENT_SCOPE)
endfunction()

# Fails (FATAL_ERROR) listing every bad name of the files, else says how many were checked.
function(lfmcts_require_good_test_names)
  lfmcts_check_test_names(problems ${ARGN})
  if(problems)
    message(FATAL_ERROR
            "Catch2 test names that catch_discover_tests cannot register (such a test never runs "
            "under ctest; a name must not contain ';' or '[' nor start with '--'):\n${problems}")
  endif()
  message(STATUS "test names: ${problems_COUNT} checked, all fine")
endfunction()

if(CMAKE_SCRIPT_MODE_FILE STREQUAL CMAKE_CURRENT_LIST_FILE)
  if(DEFINED DIR)
    file(GLOB_RECURSE FILES ${DIR}/*.cpp)
  elseif(NOT DEFINED FILES)
    message(FATAL_ERROR "usage: cmake -DFILES=a.cpp[;b.cpp...] | -DDIR=tests -P "
                        "${CMAKE_CURRENT_LIST_FILE}")
  endif()
  lfmcts_require_good_test_names(${FILES})
endif()
