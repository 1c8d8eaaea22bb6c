# The SUMO bridge. Scenario generation is plain text: tested with or without SUMO.
add_executable(test_sumo_scenario scenario.cpp)
target_link_libraries(test_sumo_scenario PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags)
target_compile_definitions(test_sumo_scenario PRIVATE LFMCTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_sumo_scenario TEST_PREFIX "sumo: ")
# SUMO's collision output, read from a hand-written file: no SUMO needed either.
add_executable(test_sumo_collision_output collision_output.cpp)
target_link_libraries(test_sumo_collision_output PRIVATE lfmcts_catch_main lfmcts::lfmcts
                                                         lfmcts_dev_flags)
catch_discover_tests(test_sumo_collision_output TEST_PREFIX "sumo: ")

# The bridge against real SUMO: needs the bridge (LFMCTS_WITH_SUMO) and SUMO on PATH.
if(LFMCTS_WITH_SUMO AND LFMCTS_BUILD_APPS)
  add_executable(test_sumo_bridge bridge_cli.cpp)
  target_link_libraries(test_sumo_bridge PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags)
  target_compile_definitions(test_sumo_bridge PRIVATE
    LFMCTS_SUMO_BRIDGE_BINARY="$<TARGET_FILE:sumo_bridge>"
    LFMCTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_sumo_bridge sumo_bridge)
  catch_discover_tests(test_sumo_bridge TEST_PREFIX "sumo: " PROPERTIES LABELS sumo TIMEOUT 300)
else()
  # Never dropped silently: ctest lists this test as skipped, with the reason in its output.
  add_test(NAME "sumo: bridge tests need SUMO, not built here"
           COMMAND sh -c "echo 'skipped: the SUMO bridge is not built (LFMCTS_WITH_SUMO=OFF, or the SUMO client libtracicpp or libsumo/libtraci.h was not found: install the Debian package sumo with scripts/install-deps.sh)'; exit 77")
  set_tests_properties("sumo: bridge tests need SUMO, not built here" PROPERTIES SKIP_RETURN_CODE 77 LABELS sumo)
endif()
