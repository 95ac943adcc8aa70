# loopsim::image — images on the CPU, no GL: the Image type (image.hpp), PNG files through libpng,
# image comparison, the overlay font and the plots. Built with or without the renderer.
add_library(loopsim_image
  png_io.cpp
  image_diff.cpp
  overlay.cpp
  plot.cpp
)
add_library(loopsim::image ALIAS loopsim_image)
set_target_properties(loopsim_image PROPERTIES EXPORT_NAME image)
target_include_directories(loopsim_image PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/loopsim>)
target_link_libraries(loopsim_image PRIVATE PNG::PNG PkgConfig::LIBDEFLATE)

# loopsim::render — scene building, the OSMesa renderer, meshes through assimp, the scene's render
# block (frame_settings: its parser is used only where frames are drawn). Only with
# LOOPSIM_WITH_RENDER.
if(LOOPSIM_WITH_RENDER)
  add_library(loopsim_render
    draw_list.cpp
    gl_context.cpp
    mesh_cache.cpp
    renderer.cpp
    frame_settings.cpp
  )
  add_library(loopsim::render ALIAS loopsim_render)
  set_target_properties(loopsim_render PROPERTIES EXPORT_NAME render)
  target_include_directories(loopsim_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/loopsim>)
  # libOSMesa is opened with dlopen at the first GL context (gl_context.cpp), not linked: only its
  # headers are used here, and a process that draws no frame does not load it and its LLVM.
  target_include_directories(loopsim_render PRIVATE ${OSMESA_INCLUDE_DIRS})
  target_link_libraries(loopsim_render PUBLIC loopsim::core loopsim::image
                        PRIVATE assimp::assimp meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS})
endif()
