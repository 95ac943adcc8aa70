cmake_minimum_required(VERSION 3.25)
project(loopsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LOOPSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LOOPSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LOOPSIM_BUILD_BENCHMARKS "Build the Google Benchmark executables (tools/bench)" ON)
set(LOOPSIM_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Folder with the paper, external URDF files and reference data (tests that need it are skipped when absent)")

option(LOOPSIM_FUZZ "Build the libFuzzer targets (tests/fuzz; needs clang and LOOPSIM_SANITIZE)" OFF)
if(LOOPSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The code's own test for it (gcc defines __SANITIZE_ADDRESS__, clang does not).
  add_compile_definitions(LOOPSIM_SANITIZED)
endif()
if(LOOPSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT LOOPSIM_SANITIZE)
    message(FATAL_ERROR "LOOPSIM_FUZZ needs clang++ (Debian 'clang' and 'libfuzzer-14-dev') and LOOPSIM_SANITIZE=ON")
  endif()
  # Coverage instrumentation on the code the fuzz targets explore (src/CMakeLists.txt: the
  # readers, the model builder, assembly and rank), not on the whole suite, whose numeric tests it
  # would slow; the fuzz executables add libFuzzer's main (tests/fuzz/CMakeLists.txt).
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

# Every dependency comes from a Debian 12 package; a missing one stops the configure step with the
# package to install (tools/setup installs them all).
macro(loopsim_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "loopsim needs ${pkg}: install the Debian package '${debian}' (or run tools/setup)")
  endif()
endmacro()

loopsim_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
loopsim_require(urdfdom liburdfdom-dev)
loopsim_require(console_bridge libconsole-bridge-dev)
loopsim_require(tinyxml2 libtinyxml2-dev)
loopsim_require(yaml-cpp libyaml-cpp-dev)
loopsim_require(nlohmann_json nlohmann-json3-dev)
loopsim_require(CLI11 libcli11-dev)
loopsim_require(PNG libpng-dev)  # the images and plots (render/: loopsim::image), also without the renderer
find_package(Threads REQUIRED)
find_package(PkgConfig QUIET)
# libdeflate writes the PNG files (render/png_io.cpp: 2× faster than zlib through libpng, smaller).
if(PkgConfig_FOUND)
  pkg_check_modules(LIBDEFLATE QUIET IMPORTED_TARGET libdeflate)
endif()
if(NOT LIBDEFLATE_FOUND)
  message(FATAL_ERROR "loopsim needs libdeflate and pkg-config: install the Debian packages 'libdeflate-dev' and 'pkg-config' (or run tools/setup)")
endif()

# The off-screen renderer (loopsim::render: frames of `loopsim run`, `loopsim render`,
# Simulation.render()) needs OSMesa, assimp and meshoptimizer; without it the core, the runs
# without frames, the sweeps and the plots build and work. ON by default where all three are found.
find_package(assimp QUIET)
find_package(meshoptimizer CONFIG QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
endif()
set(loopsim_render_missing "")
if(NOT OSMESA_FOUND)
  list(APPEND loopsim_render_missing "OSMesa (libosmesa6-dev)")
endif()
if(NOT assimp_FOUND)
  list(APPEND loopsim_render_missing "assimp (libassimp-dev)")
endif()
if(NOT meshoptimizer_FOUND)
  list(APPEND loopsim_render_missing "meshoptimizer (libmeshoptimizer-dev)")
endif()
if(loopsim_render_missing)
  set(loopsim_render_default OFF)
else()
  set(loopsim_render_default ON)
endif()
if(NOT DEFINED LOOPSIM_WITH_RENDER AND loopsim_render_missing)
  list(JOIN loopsim_render_missing ", " loopsim_render_missing_text)
  message(STATUS "LOOPSIM_WITH_RENDER is OFF (rendering needs ${loopsim_render_missing_text})")
endif()
option(LOOPSIM_WITH_RENDER "Build the OSMesa renderer (needs libosmesa6-dev, libassimp-dev, libmeshoptimizer-dev)" ${loopsim_render_default})
if(LOOPSIM_WITH_RENDER)
  if(NOT OSMESA_FOUND)
    message(FATAL_ERROR "loopsim needs OSMesa for off-screen rendering: install the Debian package 'libosmesa6-dev' (or run tools/setup), or configure with -DLOOPSIM_WITH_RENDER=OFF")
  endif()
  if(NOT assimp_FOUND)
    message(FATAL_ERROR "loopsim needs assimp for rendering: install the Debian package 'libassimp-dev' (or run tools/setup), or configure with -DLOOPSIM_WITH_RENDER=OFF")
  endif()
  if(NOT meshoptimizer_FOUND)
    message(FATAL_ERROR "loopsim needs meshoptimizer for rendering: install the Debian package 'libmeshoptimizer-dev' (or run tools/setup), or configure with -DLOOPSIM_WITH_RENDER=OFF")
  endif()
endif()

# The Python module (src/python): pybind11 and numpy from Debian (python3-dev, pybind11-dev,
# python3-numpy). Not in the sanitizer build: an instrumented extension needs the sanitizer runtime
# preloaded into the interpreter.
# Debian's python3-numpy, python3-pytest and pybind11 are the system interpreter's: prefer it to
# another python3 earlier on the PATH (pass -DPython3_EXECUTABLE=... to choose).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(Python3_FOUND AND pybind11_FOUND AND NOT LOOPSIM_SANITIZE)
  set(loopsim_python_default ON)
else()
  set(loopsim_python_default OFF)
endif()
option(LOOPSIM_WITH_PYTHON "Build the Python module (needs python3-dev, pybind11-dev, python3-numpy)" ${loopsim_python_default})
if(LOOPSIM_WITH_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "LOOPSIM_WITH_PYTHON needs pybind11: install the Debian packages 'pybind11-dev' and 'python3-dev' (or run tools/setup)")
  endif()
  # The static libraries go into the extension module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

add_subdirectory(src)
add_subdirectory(render)
add_subdirectory(tools)
if(LOOPSIM_WITH_PYTHON)
  add_subdirectory(src/python)
endif()

# loopsim::loopsim: everything a program needs (the core, the images and plots, the renderer when
# built, and the run-a-scene layer).
add_library(loopsim_all INTERFACE)
target_link_libraries(loopsim_all INTERFACE loopsim_app)
set_target_properties(loopsim_all PROPERTIES EXPORT_NAME loopsim)
add_library(loopsim::loopsim ALIAS loopsim_all)

# cmake --install: the libraries (static), the headers under include/loopsim/ (the tree's layout:
# <loopsim/loopsim.hpp> is the API's one header), the CLI, a CMake package (find_package(loopsim)
# → loopsim::loopsim) and a pkg-config file; with the Python module, the package loopsim in
# LOOPSIM_PYTHON_INSTALL_DIR. tests/install builds an outside project against such a prefix.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# Without the renderer: neither loopsim_render nor the headers of the GL side (the renderer, the
# draw list, the meshes, the frame settings, the frame writer).
set(loopsim_libraries loopsim_core loopsim_image)
set(loopsim_gl_headers "")
if(LOOPSIM_WITH_RENDER)
  list(APPEND loopsim_libraries loopsim_render)
else()
  foreach(h draw_list.hpp mesh_cache.hpp renderer.hpp shading.hpp frame_settings.hpp frame_writer.hpp)
    list(APPEND loopsim_gl_headers PATTERN ${h} EXCLUDE)
  endforeach()
endif()
install(TARGETS ${loopsim_libraries} loopsim_app loopsim_all EXPORT loopsimTargets
        ARCHIVE DESTINATION lib LIBRARY DESTINATION lib)
install(TARGETS loopsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/loopsim FILES_MATCHING PATTERN "*.hpp"
        PATTERN "python" EXCLUDE PATTERN "yaml_document.hpp" EXCLUDE ${loopsim_gl_headers})
install(DIRECTORY render/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/loopsim/render FILES_MATCHING PATTERN "*.hpp"
        PATTERN "gl_context.hpp" EXCLUDE ${loopsim_gl_headers})
install(EXPORT loopsimTargets NAMESPACE loopsim:: DESTINATION lib/cmake/loopsim)
configure_package_config_file(src/loopsimConfig.cmake.in ${CMAKE_BINARY_DIR}/loopsimConfig.cmake
                              INSTALL_DESTINATION lib/cmake/loopsim)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/loopsimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/loopsimConfig.cmake ${CMAKE_BINARY_DIR}/loopsimConfigVersion.cmake
        DESTINATION lib/cmake/loopsim)
if(LOOPSIM_WITH_RENDER)
  set(LOOPSIM_PC_RENDER_REQUIRES " assimp")  # libOSMesa: opened with dlopen, not linked
  set(LOOPSIM_PC_RENDER_LIBS " -lloopsim_render")
  set(LOOPSIM_PC_RENDER_DEPS " -lmeshoptimizer -ldl")
endif()
configure_file(src/loopsim.pc.in ${CMAKE_BINARY_DIR}/loopsim.pc @ONLY)
# Relocatable (prefix from the file's own folder), so it sits in lib/pkgconfig.
install(FILES ${CMAKE_BINARY_DIR}/loopsim.pc DESTINATION lib/pkgconfig)

if(LOOPSIM_BUILD_TESTS)
  loopsim_require(GTest libgtest-dev)
  enable_testing()
  add_subdirectory(tests)
endif()
