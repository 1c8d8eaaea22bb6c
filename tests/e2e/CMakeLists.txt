# End-to-end tests of the binaries (highway, agreement, replay, nn_train): run them on short
# scenarios and read their files.
file(GLOB _e2e_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_e2e ${_e2e_sources})
target_link_libraries(test_e2e PRIVATE lfmcts_catch_main lfmcts::lfmcts lfmcts_dev_flags
                                       lfmcts_zlib)
target_compile_definitions(test_e2e PRIVATE
  LFMCTS_HIGHWAY_BINARY="$<TARGET_FILE:highway>"
  LFMCTS_AGREEMENT_BINARY="$<TARGET_FILE:agreement>"
  LFMCTS_REPLAY_BINARY="$<TARGET_FILE:replay>"
  LFMCTS_NN_TRAIN_BINARY="$<TARGET_FILE:nn_train>"
  LFMCTS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_e2e highway agreement replay nn_train)
catch_discover_tests(test_e2e TEST_PREFIX "e2e: ")

# Replays in a real browser: headless Chromium opens generated replays (tests/replay/). Once, in
# the release build: the browser is not ours to sanitise.
foreach(case scene collision size compare)
  add_test(NAME "replay browser: ${case}"
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/replay/browser_test.py ${case}
                   --highway $<TARGET_FILE:highway> --replay $<TARGET_FILE:replay>
                   --source ${PROJECT_SOURCE_DIR})
  set_tests_properties("replay browser: ${case}" PROPERTIES LABELS "browser;no-sanitize"
                       TIMEOUT 300)
endforeach()
