find_package(Catch2 2 REQUIRED)
include(Catch)

# Test names catch_discover_tests cannot register (';' or '[' in them, or a leading "--") make
# tests that silently never run under ctest: refuse them at configure time, naming file and
# line (a regex over the sources, cmake/CheckTestNames.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/CheckTestNames.cmake)
file(GLOB_RECURSE _test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
lfmcts_require_good_test_names(${_test_sources})
# Configuring again checks edits to existing files; so does this test, without configuring.
add_test(NAME "test names: every Catch2 test name under tests/ registers"
         COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckTestNames.cmake)
# The checker itself: it fails on a fixture of bad names, naming each one's line (marked
# "// bad: WHY" in the fixture), and passes a fixture of good ones.
foreach(case bad good)
  add_test(NAME "test names: the checker on the ${case} fixture"
           COMMAND ${CMAKE_COMMAND} -DCHECKER=${PROJECT_SOURCE_DIR}/cmake/CheckTestNames.cmake
                   -DFIXTURE=${CMAKE_CURRENT_SOURCE_DIR}/cmake/${case}_names.cpp.in
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_test_names.cmake)
endforeach()

# One Catch2 main, shared by every test program.
add_library(lfmcts_catch_main STATIC main.cpp)
target_link_libraries(lfmcts_catch_main PUBLIC Catch2::Catch2 lfmcts_dev_flags)

# One test program per module: every .cpp under tests/<module>/ is part of it.
foreach(module core lanefree highway nn)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(_sources)
    add_executable(test_${module} ${_sources})
    target_link_libraries(test_${module} PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags
                                                 lfmcts_zlib)
    target_compile_definitions(test_${module} PRIVATE
      LFMCTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      LFMCTS_BINARY_DIR="${PROJECT_BINARY_DIR}")
    catch_discover_tests(test_${module} TEST_PREFIX "${module}: "
                         PROPERTIES ENVIRONMENT "LFMCTS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    # Four files of tests/highway/ compiled as one batch take 57 s of CPU against 160 s one by
    # one (GCC 12, -O3): most of a file's time is parsing and instantiating the same headers.
    # So file-scope names must not repeat within a module (shared ones live in its helpers).
    if(LFMCTS_UNITY_TESTS AND module MATCHES "^(core|highway)$")
      set_target_properties(test_${module} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
    endif()
  endif()
endforeach()
# These two replace the global operator new and delete: each compiles alone, so that no other
# file's code inlines the replacements (GCC's -Wmismatched-new-delete).
set_source_files_properties(core/allocation_test.cpp highway/allocation.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# Checks that a build cannot make show as skipped in ctest, not as passed: the allocation count
# of the network's forward pass needs glibc's malloc, which the sanitizers replace.
if(LFMCTS_SANITIZE)
  add_test(NAME "nn: mlp: no heap allocation per forward call once warm (needs a build without sanitizers)"
           COMMAND ${CMAKE_COMMAND} -E echo "skipped: the sanitizers replace malloc")
  set_tests_properties("nn: mlp: no heap allocation per forward call once warm (needs a build without sanitizers)"
                       PROPERTIES SKIP_REGULAR_EXPRESSION "^skipped:")
endif()

# The prior contract again with libstdc++'s assertions, under which undefined behaviour in the
# search (such as reading an unset optional) aborts.
add_executable(test_core_assertions core/prior_contract_test.cpp)
target_link_libraries(test_core_assertions PRIVATE lfmcts_catch_main lfmcts::core lfmcts_dev_flags)
target_compile_definitions(test_core_assertions PRIVATE _GLIBCXX_ASSERTIONS)
catch_discover_tests(test_core_assertions TEST_PREFIX "core (_GLIBCXX_ASSERTIONS): ")

# The parallel searches alone, for the ThreadSanitizer run of scripts/test.sh (quick to build).
add_executable(test_core_threads core/root_parallel_test.cpp core/tree_parallel_test.cpp)
target_link_libraries(test_core_threads PRIVATE lfmcts_catch_main lfmcts::core Threads::Threads
                                                lfmcts_dev_flags)
catch_discover_tests(test_core_threads TEST_PREFIX "core (threads): ")

# The highway's multi-threaded tests alone (the thread pool, the 1-or-3-thread determinism run),
# for the ThreadSanitizer stage of scripts/test.sh: building all of test_highway under TSan would
# cost minutes for tests that start no thread. Not registered with CTest (test_highway runs
# them) and built only when asked for.
add_executable(test_highway_threads EXCLUDE_FROM_ALL highway/simulator.cpp highway/thread_pool.cpp)
target_link_libraries(test_highway_threads PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags)
target_compile_definitions(test_highway_threads PRIVATE LFMCTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                        LFMCTS_BINARY_DIR="${PROJECT_BINARY_DIR}")

# ODR check: two translation units that include every public header, linked together.
# With zlib, the two gzip headers (not in lfmcts.hpp) too.
# A thread pool that cannot start its threads throws (its own process: it forks and limits
# threads); skipped, not passed, where the limit has no effect.
add_executable(test_thread_pool_limit thread_pool_limit.cpp)
target_link_libraries(test_thread_pool_limit PRIVATE lfmcts::lfmcts lfmcts_dev_flags)
add_test(NAME "highway: thread pool: a thread that cannot start is an error, not a deadlock"
         COMMAND test_thread_pool_limit)
set_tests_properties("highway: thread pool: a thread that cannot start is an error, not a deadlock"
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# The committed replay viewer header is the one the assets make (CMakeLists.txt).
add_test(NAME "replay: the committed viewer header is current"
         COMMAND ${CMAKE_COMMAND} -DASSETS=${PROJECT_SOURCE_DIR}/assets/replay
                 -DCHECK=${PROJECT_SOURCE_DIR}/include/lfmcts/replay/viewer.hpp
                 -P ${PROJECT_SOURCE_DIR}/cmake/EmbedReplayViewer.cmake)

add_executable(test_odr odr_a.cpp odr_b.cpp)
target_link_libraries(test_odr PRIVATE lfmcts::lfmcts lfmcts_dev_flags lfmcts_zlib)
add_test(NAME "odr: every public header in two translation units" COMMAND test_odr)

# Core headers compile with the standard library alone (no Eigen, no nlohmann_json).
add_executable(test_core_standalone core_standalone.cpp)
target_link_libraries(test_core_standalone PRIVATE lfmcts::core lfmcts_dev_flags)
add_test(NAME "core: headers need only the standard library" COMMAND test_core_standalone)

# The network module without the x86 kernels (generic path only), as non-x86 builds get it.
add_executable(test_nn_generic_only nn_generic_only.cpp)
target_link_libraries(test_nn_generic_only PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags)
catch_discover_tests(test_nn_generic_only TEST_PREFIX "nn: ")

# Compile-fail tests: each file must fail to compile with the message named on its first line.
file(GLOB _fail_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/*.cpp)
foreach(src ${_fail_sources})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME "compile_fail: ${name}"
           COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER}
                   -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include -DSOURCE=${src}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/check.cmake)
endforeach()

# Package test: install into a scratch prefix and build an outside project with find_package.
add_test(NAME "package: find_package(lfmcts) from an installed tree"
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_test
                 -DCXX=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package/check.cmake)
set_tests_properties("package: find_package(lfmcts) from an installed tree" PROPERTIES TIMEOUT 600)

# The Python module (python/, LFMCTS_PYTHON): tests/python/test_*.py under pytest, with the
# package from the build tree and the highway binary whose results the module must match.
if(LFMCTS_PYTHON)
  set(_python_test "python: pytest tests/python")
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE _no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest)
    add_test(NAME "${_python_test}" COMMAND ${CMAKE_COMMAND} -E echo
             "skipped: ${Python_EXECUTABLE} has no pytest or numpy (python3-pytest, python3-numpy)")
    set_tests_properties("${_python_test}" PROPERTIES SKIP_REGULAR_EXPRESSION "^skipped:")
  else()
    add_test(NAME "${_python_test}"
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set(_python_env PYTHONPATH=${PROJECT_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1)
    if(LFMCTS_BUILD_APPS)
      list(APPEND _python_env LFMCTS_HIGHWAY=$<TARGET_FILE:highway>)
    endif()
    set_tests_properties("${_python_test}" PROPERTIES ENVIRONMENT "${_python_env}" TIMEOUT 300)
  endif()
endif()

# The SUMO bridge (its real-SUMO tests report themselves skipped without SUMO).
add_subdirectory(sumo)
# Tests of scripts/sweep, which drives the highway binary.
if(LFMCTS_BUILD_APPS)
  add_subdirectory(sweep)
endif()

# End-to-end tests of the programs (apps/).
if(LFMCTS_BUILD_APPS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
# The programs moved from examples/ to apps/; their old paths, which sweep plans pin, stay for
# one release (apps/CMakeLists.txt): a plan pinned to <build>/examples/highway resumes.
if(LFMCTS_BUILD_APPS)
  add_test(NAME "apps: the old path <build>/examples/highway of pinned sweep plans still runs it"
           COMMAND ${PROJECT_BINARY_DIR}/examples/highway --planner mcts --print-config)
endif()
# The batched Connect Four example checks each interleaved search against its unbatched run and
# exits 1 when one differs.
if(LFMCTS_BUILD_EXAMPLES)
  add_test(NAME "examples: connect_four --batched 24 gives every search its unbatched tree"
           COMMAND connect_four --batched 24 --iterations 300)
endif()
