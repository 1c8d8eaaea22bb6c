# The Python module lfmcts (docs/python.md): a package, lfmcts/ (its pure-Python parts, copied
# here) around the compiled lfmcts._lfmcts (module.cpp, env.cpp), laid out in <build>/python/ so that
# PYTHONPATH=<build>/python imports it from the build tree. `cmake --install` puts the package
# in LFMCTS_PYTHON_INSTALL_DIR under the prefix: lib/python3.X/dist-packages, which Debian's
# interpreter searches under both /usr/local (the default prefix) and /usr.
set(_package_dir ${PROJECT_BINARY_DIR}/python/lfmcts)
set(LFMCTS_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package lfmcts (under the prefix)")

# NO_EXTRAS: no link-time optimisation (a slow link for a header-only library's one unit).
pybind11_add_module(lfmcts_python MODULE NO_EXTRAS module.cpp env.cpp)
target_link_libraries(lfmcts_python PRIVATE lfmcts::lfmcts lfmcts_dev_flags lfmcts_zlib)
set_target_properties(lfmcts_python PROPERTIES OUTPUT_NAME _lfmcts
                                               LIBRARY_OUTPUT_DIRECTORY ${_package_dir})

file(GLOB _python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lfmcts/*.py)
foreach(src ${_python_sources})
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${_package_dir}/${name} COPYONLY)
endforeach()

install(TARGETS lfmcts_python LIBRARY DESTINATION ${LFMCTS_PYTHON_INSTALL_DIR}/lfmcts)
install(FILES ${_python_sources} DESTINATION ${LFMCTS_PYTHON_INSTALL_DIR}/lfmcts)
