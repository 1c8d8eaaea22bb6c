find_package(CLI11 2 REQUIRED)
# Small programs that teach the API: every examples/*.cpp is one program named after its file
# (corridor: a single-agent domain with a known optimum; connect_four: a two-player game with
# legal actions). The tools (highway, sumo_bridge, agreement, nn_train, replay) are in apps/.
file(GLOB _examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_examples})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfmcts::lfmcts CLI11::CLI11 lfmcts_dev_flags)
endforeach()
