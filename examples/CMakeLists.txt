find_package(CLI11 2 REQUIRED)
# Every examples/*.cpp is one program named after its file (examples/highway.cpp -> highway).
# sumo_bridge.cpp needs SUMO's TraCI client: built only with LFMCTS_WITH_SUMO. lfmcts_zlib:
# gzip output (LFMCTS_HAVE_ZLIB), see the top-level CMakeLists.txt.
file(GLOB _examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT LFMCTS_WITH_SUMO)
  list(FILTER _examples EXCLUDE REGEX "/sumo_[^/]*\\.cpp$")
endif()
foreach(src ${_examples})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfmcts::lfmcts CLI11::CLI11 lfmcts_dev_flags lfmcts_zlib)
  if(name MATCHES "^sumo_")
    target_link_libraries(${name} PRIVATE lfmcts::sumo)
  endif()
endforeach()
