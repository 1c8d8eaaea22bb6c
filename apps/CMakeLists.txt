find_package(CLI11 2 REQUIRED)
# The programs the scripts and users run (docs: README.md, Layout): every apps/*.cpp is one
# program named after its file (apps/highway.cpp -> highway), built into <build>/apps/.
# sumo_bridge.cpp needs SUMO's TraCI client: built only with LFMCTS_WITH_SUMO. lfmcts_zlib:
# gzip output (LFMCTS_HAVE_ZLIB), see the top-level CMakeLists.txt.
#
# Until this release they were examples/*.cpp, built into <build>/examples/; sweep plans pin the
# highway binary's absolute path, so each program is also linked there (a symbolic link), and an
# old plan resumes. The links go with the next release.
file(GLOB _apps CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT LFMCTS_WITH_SUMO)
  list(FILTER _apps EXCLUDE REGEX "/sumo_[^/]*\\.cpp$")
endif()
set(_old_dir ${PROJECT_BINARY_DIR}/examples)
file(MAKE_DIRECTORY ${_old_dir})
foreach(src ${_apps})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfmcts::lfmcts CLI11::CLI11 lfmcts_dev_flags lfmcts_zlib)
  if(name MATCHES "^sumo_")
    target_link_libraries(${name} PRIVATE lfmcts::sumo)
  endif()
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:${name}> ${_old_dir}/${name}
    VERBATIM)
endforeach()
