cmake_minimum_required(VERSION 3.20)

file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/lfmcts/version.hpp" _lfmcts_version_hpp)
string(REGEX MATCH "LFMCTS_VERSION_MAJOR ([0-9]+)" _ "${_lfmcts_version_hpp}")
set(_major "${CMAKE_MATCH_1}")
string(REGEX MATCH "LFMCTS_VERSION_MINOR ([0-9]+)" _ "${_lfmcts_version_hpp}")
set(_minor "${CMAKE_MATCH_1}")
string(REGEX MATCH "LFMCTS_VERSION_PATCH ([0-9]+)" _ "${_lfmcts_version_hpp}")
set(_patch "${CMAKE_MATCH_1}")

project(lfmcts VERSION ${_major}.${_minor}.${_patch} LANGUAGES CXX
        DESCRIPTION "Header-only MCTS with neural guidance for lane-free autonomous driving")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(LFMCTS_BUILD_TESTS "Build the lfmcts tests" ${PROJECT_IS_TOP_LEVEL})
option(LFMCTS_BUILD_APPS "Build the lfmcts programs in apps/ (highway, sumo_bridge, agreement, nn_train, replay)" ${PROJECT_IS_TOP_LEVEL})
option(LFMCTS_BUILD_EXAMPLES "Build the small example programs in examples/ (corridor, connect_four)" ${PROJECT_IS_TOP_LEVEL})
option(LFMCTS_BUILD_BENCHMARKS "Build the lfmcts Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(LFMCTS_BENCH_NATIVE "Build benchmarks with -O3 -march=native (never applied to the library targets)" OFF)
set(LFMCTS_SANITIZE OFF CACHE STRING
    "Sanitizers for our own targets: OFF, ON (AddressSanitizer and UndefinedBehaviorSanitizer) or thread (ThreadSanitizer)")
option(LFMCTS_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
option(LFMCTS_WERROR "Treat warnings as errors on our own targets" ${PROJECT_IS_TOP_LEVEL})
# The highway and core test programs compile in batches of 5 files per compiler run (CMake's
# unity build): their files share the heavy headers, which a batch parses and instantiates once.
# OFF compiles one file per run, quicker to rebuild after editing a single test.
option(LFMCTS_UNITY_TESTS "Build test_highway and test_core in unity batches of 5 files" ON)

# ---------------------------------------------------------------------------------------------
# lfmcts::core: the generic search. Standard library only.
add_library(lfmcts_core INTERFACE)
add_library(lfmcts::core ALIAS lfmcts_core)
set_target_properties(lfmcts_core PROPERTIES EXPORT_NAME core)
target_compile_features(lfmcts_core INTERFACE cxx_std_20)
target_include_directories(lfmcts_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# LFMCTS_CORE_ONLY: only lfmcts::core (standard library only), for a planner that embeds the
# generic search: Eigen, nlohmann_json, SUMO, the tests, examples and benchmarks are not looked
# for, and `cmake --install` installs the core and the package config with component `core`.
option(LFMCTS_CORE_ONLY "Only the generic search lfmcts::core (no Eigen, no nlohmann_json)" OFF)
if(LFMCTS_CORE_ONLY)
  message(STATUS "lfmcts: core only (LFMCTS_CORE_ONLY=ON): lfmcts::core, no tests, examples or benchmarks")
  install(DIRECTORY include/lfmcts/core DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lfmcts)
  install(TARGETS lfmcts_core EXPORT lfmctsCoreTargets)
  install(EXPORT lfmctsCoreTargets NAMESPACE lfmcts:: DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
  configure_package_config_file(cmake/lfmctsConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
  return()
endif()

# lfmcts::lfmcts: everything (core, nn, lanefree, highway). Needs Eigen and nlohmann_json.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)
add_library(lfmcts INTERFACE)
add_library(lfmcts::lfmcts ALIAS lfmcts)
set_target_properties(lfmcts PROPERTIES EXPORT_NAME lfmcts)
target_link_libraries(lfmcts INTERFACE lfmcts_core Eigen3::Eigen nlohmann_json::nlohmann_json
                                       Threads::Threads)
target_compile_definitions(lfmcts INTERFACE
  $<BUILD_INTERFACE:LFMCTS_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models">
  $<INSTALL_INTERFACE:LFMCTS_MODEL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/lfmcts/models">)

# lfmcts::sumo: the SUMO bridge (lfmcts/sumo/), for this project's own programs. It needs
# SUMO's C++ TraCI client, which Debian's sumo package ships (libtracicpp.so and
# /usr/include/libsumo/libtraci.h); without it the bridge, its tests and its benchmark are not
# built (the tests then report themselves skipped). Not exported: an installed tree's users
# link libtracicpp themselves.
find_path(LFMCTS_SUMO_INCLUDE_DIR libsumo/libtraci.h)
find_library(LFMCTS_TRACI_LIBRARY tracicpp)
if(LFMCTS_SUMO_INCLUDE_DIR AND LFMCTS_TRACI_LIBRARY)
  set(_lfmcts_sumo_found ON)
else()
  set(_lfmcts_sumo_found OFF)
endif()
option(LFMCTS_WITH_SUMO "Build the SUMO bridge (needs libtracicpp and libsumo/libtraci.h)"
       ${_lfmcts_sumo_found})
if(LFMCTS_WITH_SUMO AND NOT _lfmcts_sumo_found)
  message(FATAL_ERROR "LFMCTS_WITH_SUMO=ON but SUMO's libtracicpp or libsumo/libtraci.h was not "
                      "found (install Debian's sumo package: scripts/install-deps.sh)")
endif()
if(LFMCTS_WITH_SUMO)
  add_library(lfmcts_sumo INTERFACE)
  add_library(lfmcts::sumo ALIAS lfmcts_sumo)
  target_include_directories(lfmcts_sumo SYSTEM INTERFACE ${LFMCTS_SUMO_INCLUDE_DIR})
  target_link_libraries(lfmcts_sumo INTERFACE lfmcts ${LFMCTS_TRACI_LIBRARY})
  message(STATUS "lfmcts: SUMO bridge on (${LFMCTS_TRACI_LIBRARY})")
else()
  message(STATUS "lfmcts: SUMO bridge off (LFMCTS_WITH_SUMO=OFF or libtracicpp not found)")
endif()

# zlib: gzip-compressed output (lfmcts/highway/gzip_stream.hpp) and .gz datasets
# (lfmcts/nn/dataset_gz.hpp), for this project's own programs. The library does not need it:
# those two headers are included only by code that asks for gzip, which links ZLIB::ZLIB
# itself, and nothing else includes them. lfmcts_zlib (not exported) carries the link and
# LFMCTS_HAVE_ZLIB=1 or 0 for the examples and tests; with LFMCTS_WITH_ZLIB=OFF the highway
# binary refuses --gzip and --record FILE.gz, and nn_train .gz datasets, as bad input (exit 2).
find_package(ZLIB QUIET)
option(LFMCTS_WITH_ZLIB "gzip output of the highway binary and .gz datasets of nn_train (zlib)"
       ${ZLIB_FOUND})
if(LFMCTS_WITH_ZLIB AND NOT ZLIB_FOUND)
  message(FATAL_ERROR "LFMCTS_WITH_ZLIB=ON but zlib was not found (install Debian's zlib1g-dev: "
                      "scripts/install-deps.sh), or configure with -DLFMCTS_WITH_ZLIB=OFF to "
                      "build without gzip output")
endif()
add_library(lfmcts_zlib INTERFACE)
if(LFMCTS_WITH_ZLIB)
  target_link_libraries(lfmcts_zlib INTERFACE ZLIB::ZLIB)
  target_compile_definitions(lfmcts_zlib INTERFACE LFMCTS_HAVE_ZLIB=1)
  message(STATUS "lfmcts: gzip output on (zlib ${ZLIB_VERSION_STRING})")
else()
  target_compile_definitions(lfmcts_zlib INTERFACE LFMCTS_HAVE_ZLIB=0)
  message(STATUS "lfmcts: gzip output off (LFMCTS_WITH_ZLIB=OFF or zlib not found): --gzip and "
                 ".gz files are refused")
endif()

# The Python module lfmcts (python/, docs/python.md): pybind11 for Debian's /usr/bin/python3
# (FindPython; another interpreter with -DPython_EXECUTABLE=...). On by default when pybind11
# and the interpreter's headers are found and this is the top-level project (a project that
# vendors lfmcts with add_subdirectory builds no module unless it asks), and never in a
# sanitizer tree: an ASan module does not load in a plain interpreter.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter of the lfmcts module")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND AND NOT LFMCTS_SANITIZE AND PROJECT_IS_TOP_LEVEL)
  set(_lfmcts_python_found ON)
else()
  set(_lfmcts_python_found OFF)
endif()
option(LFMCTS_PYTHON "Build the Python module lfmcts (needs pybind11 and Python's headers)"
       ${_lfmcts_python_found})
if(LFMCTS_SANITIZE)
  message(STATUS "lfmcts: Python module off: a sanitizer build (LFMCTS_SANITIZE) cannot load it")
  set(LFMCTS_PYTHON OFF)
elseif(LFMCTS_PYTHON AND NOT (Python_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "LFMCTS_PYTHON=ON but pybind11 or Python's headers were not found "
                      "(install Debian's pybind11-dev and python3-dev: scripts/install-deps.sh)")
elseif(LFMCTS_PYTHON)
  message(STATUS "lfmcts: Python module on (${Python_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
else()
  message(STATUS "lfmcts: Python module off (LFMCTS_PYTHON=OFF or pybind11 not found)")
endif()

# ---------------------------------------------------------------------------------------------
# The replay viewer: its page (assets/replay/) embedded into a header at build time
# (cmake/EmbedReplayViewer.cmake). The header is committed (include/lfmcts/replay/viewer.hpp), so
# header-only users need no build step; the test "replay: the committed viewer header is current"
# compares it with a fresh one, and `--target update_replay_viewer_header` refreshes it.
set(_viewer_assets ${CMAKE_CURRENT_SOURCE_DIR}/assets/replay)
set(_viewer_header ${CMAKE_CURRENT_BINARY_DIR}/generated/lfmcts/replay/viewer.hpp)
add_custom_command(OUTPUT ${_viewer_header}
  COMMAND ${CMAKE_COMMAND} -DASSETS=${_viewer_assets} -DOUT=${_viewer_header}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedReplayViewer.cmake
  DEPENDS ${_viewer_assets}/viewer.html ${_viewer_assets}/viewer.css ${_viewer_assets}/viewer.js
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedReplayViewer.cmake
  COMMENT "Embedding the replay viewer (assets/replay) into a header")
add_custom_target(replay_viewer_header ALL DEPENDS ${_viewer_header})
add_custom_target(update_replay_viewer_header
  COMMAND ${CMAKE_COMMAND} -E copy ${_viewer_header}
          ${CMAKE_CURRENT_SOURCE_DIR}/include/lfmcts/replay/viewer.hpp
  DEPENDS replay_viewer_header
  COMMENT "Copying the generated viewer header into include/lfmcts/replay/viewer.hpp")

# ---------------------------------------------------------------------------------------------
# Install and export.
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/models OPTIONAL)
# Two export sets: component `core` (lfmcts::core, no dependencies) and component `lfmcts`
# (lfmcts::lfmcts, which needs Eigen, nlohmann_json and Threads); see cmake/lfmctsConfig.cmake.in.
install(TARGETS lfmcts_core EXPORT lfmctsCoreTargets)
install(EXPORT lfmctsCoreTargets NAMESPACE lfmcts:: DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
install(TARGETS lfmcts EXPORT lfmctsTargets)
install(EXPORT lfmctsTargets NAMESPACE lfmcts:: DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
configure_package_config_file(cmake/lfmctsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/lfmctsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_DATADIR}/lfmcts/cmake)

# ---------------------------------------------------------------------------------------------
# Our own targets (tests, examples, benchmarks) get warnings, -Werror and sanitizers; the
# INTERFACE targets above never do.
add_library(lfmcts_dev_flags INTERFACE)
target_compile_options(lfmcts_dev_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${LFMCTS_WERROR}>:-Werror>)
if(LFMCTS_SANITIZE STREQUAL "thread")
  target_compile_options(lfmcts_dev_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(lfmcts_dev_flags INTERFACE -fsanitize=thread)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")  # as below: false positives under instrumentation
    target_compile_options(lfmcts_dev_flags INTERFACE -Wno-maybe-uninitialized -Wno-tsan)
  endif()
elseif(LFMCTS_SANITIZE)
  target_compile_options(lfmcts_dev_flags INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(lfmcts_dev_flags INTERFACE -fsanitize=address,undefined
                      -fno-sanitize-recover=all)
  # GCC 12's -Wmaybe-uninitialized gives false positives inside libstdc++ (<regex>, used by
  # Catch2) when the sanitizers instrument it; the sanitizers themselves check the real thing.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(lfmcts_dev_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()

if(LFMCTS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LFMCTS_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(LFMCTS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(LFMCTS_PYTHON)
  add_subdirectory(python)
endif()
if(LFMCTS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(LFMCTS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LFMCTS_FUZZ needs clang (libFuzzer): CXX=clang++ cmake ...")
  endif()
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
