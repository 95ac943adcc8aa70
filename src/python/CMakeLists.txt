# The Python module `loopsim` (pybind11): the package src/python/loopsim/ with the extension
# loopsim._core, assembled in build/python/loopsim/ (PYTHONPATH=build/python) and installed into
# the prefix's Python site-packages. It links the same static libraries as the CLI, built as
# position-independent code for that.
pybind11_add_module(loopsim_python MODULE NO_EXTRAS module.cpp)  # no LTO: the libraries it links are not LTO objects
set_target_properties(loopsim_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/loopsim)
target_link_libraries(loopsim_python PRIVATE loopsim::app)
add_custom_command(TARGET loopsim_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/loopsim/__init__.py ${CMAKE_BINARY_DIR}/python/loopsim/__init__.py)

# Where `import loopsim` finds the package under the prefix (Debian's python3 reads
# PREFIX/lib/python3.X/dist-packages for /usr/local).
set(LOOPSIM_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Folder under the install prefix for the Python package loopsim")
install(TARGETS loopsim_python LIBRARY DESTINATION ${LOOPSIM_PYTHON_INSTALL_DIR}/loopsim)
install(FILES loopsim/__init__.py DESTINATION ${LOOPSIM_PYTHON_INSTALL_DIR}/loopsim)
