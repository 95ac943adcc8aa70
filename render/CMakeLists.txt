# loopsim::render — scene building (no GL), the OSMesa renderer, meshes through assimp, PNG.
add_library(loopsim_render
  draw_list.cpp
  gl_context.cpp
  mesh_cache.cpp
  renderer.cpp
  png_io.cpp
  image_diff.cpp
  overlay.cpp
  plot.cpp
  frame_settings.cpp
)
add_library(loopsim::render ALIAS loopsim_render)
set_target_properties(loopsim_render PROPERTIES EXPORT_NAME render)
target_include_directories(loopsim_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/loopsim>)
target_link_libraries(loopsim_render PUBLIC loopsim::core PRIVATE PkgConfig::OSMESA assimp::assimp PNG::PNG meshoptimizer::meshoptimizer)
