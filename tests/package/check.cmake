# Package tests, each an outside project built and run against lfmcts:
#   1. install the build tree into a scratch prefix; tests/package/consumer finds it with
#      find_package(lfmcts) and uses everything;
#   2. tests/package/core_consumer finds the same prefix with COMPONENTS core, with Eigen and
#      nlohmann_json hidden (CMAKE_DISABLE_FIND_PACKAGE_*);
#   3. a core-only build of the source tree (LFMCTS_CORE_ONLY, dependencies hidden) installs into
#      a second prefix, which core_consumer finds the same way;
#   3b. tests/package/consumer (a plain find_package(lfmcts REQUIRED)) is refused by that
#      prefix at configure time, naming the missing component;
#   4. tests/package/subdir_consumer vendors the source tree with add_subdirectory and
#      LFMCTS_CORE_ONLY, dependencies hidden.
set(_hide -DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON)
file(REMOVE_RECURSE ${WORK_DIR})

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed:\n${out}\n${err}")
  endif()
  set(run_step_output "${out}" PARENT_SCOPE)
endfunction()

function(build_and_run name source prefix program)
  set(build ${WORK_DIR}/${name})
  run_step("configuring ${name}" ${CMAKE_COMMAND} -S ${source} -B ${build}
           -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX}
           -DLFMCTS_SOURCE_DIR=${SOURCE_DIR} ${ARGN})
  run_step("building ${name}" ${CMAKE_COMMAND} --build ${build})
  run_step("running ${name}" ${build}/${program})
  message(STATUS "${name}: ${run_step_output}")
endfunction()

run_step("install" ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix)
build_and_run(full ${SOURCE_DIR}/tests/package/consumer ${WORK_DIR}/prefix consumer)
build_and_run(core_component ${SOURCE_DIR}/tests/package/core_consumer ${WORK_DIR}/prefix
              core_consumer ${_hide})

run_step("configuring the core-only build" ${CMAKE_COMMAND} -S ${SOURCE_DIR}
         -B ${WORK_DIR}/core-only-build -DLFMCTS_CORE_ONLY=ON -DCMAKE_CXX_COMPILER=${CXX} ${_hide})
run_step("installing the core-only build" ${CMAKE_COMMAND} --install ${WORK_DIR}/core-only-build
         --prefix ${WORK_DIR}/core-prefix)
if(EXISTS ${WORK_DIR}/core-prefix/include/lfmcts/nn)
  message(FATAL_ERROR "the core-only install must hold the core headers only")
endif()
build_and_run(core_only_install ${SOURCE_DIR}/tests/package/core_consumer ${WORK_DIR}/core-prefix
              core_consumer ${_hide})
# A plain find_package(lfmcts REQUIRED) (both components) on the core-only install: refused at
# configure time, naming the missing component.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/package/consumer
                -B ${WORK_DIR}/full_on_core_only -DCMAKE_PREFIX_PATH=${WORK_DIR}/core-prefix
                -DCMAKE_CXX_COMPILER=${CXX} ${_hide}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "find_package(lfmcts REQUIRED) on a core-only install configured:\n${out}")
endif()
if(NOT err MATCHES "component lfmcts is not installed")
  message(FATAL_ERROR "find_package(lfmcts REQUIRED) on a core-only install failed without "
                      "naming the missing component:\n${err}")
endif()
message(STATUS "full consumer on the core-only install: refused at configure time")
build_and_run(add_subdirectory ${SOURCE_DIR}/tests/package/subdir_consumer "" core_consumer
              ${_hide})
