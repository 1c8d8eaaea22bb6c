find_package(CLI11 2 REQUIRED)
# Every examples/*.cpp is one program named after its file (examples/highway.cpp -> highway).
file(GLOB _examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_examples})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfmcts::lfmcts CLI11::CLI11 lfmcts_dev_flags)
endforeach()
