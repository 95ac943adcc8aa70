# loopsim::app — a scene run to its outputs, as a library: the output sinks, summary.json (the
# RunSummary type, its only writer and reader), the ISO 7401 figures, the vehicle plot, the
# reference comparison, the report text, the rendered frames, and the sweep (sweep_*: the plan of a
# work-precision sweep or parameter study, the pool of child runs, the collection of their
# folders, the table, front, diagram and sensitivity summary, and the batch files). It sits above loopsim::core,
# loopsim::image and (with LOOPSIM_WITH_RENDER) loopsim::render; the loopsim command line
# (tools/loopsim) sits above it and adds only argument parsing, signal handlers, printing and exit
# codes. Without the renderer there is no frame writer and a scene with render.enabled is bad input
# (app/rendering.hpp); LOOPSIM_WITH_RENDER (1 or 0) tells the sources of this tree which it is.
add_library(loopsim_app
  run_summary.cpp
  run_scene.cpp
  sweep_plan.cpp
  sweep_pool.cpp
  sweep_collect.cpp
  sweep_report.cpp
  sweep_sensitivity.cpp
  sweep_batch.cpp
)
add_library(loopsim::app ALIAS loopsim_app)
set_target_properties(loopsim_app PROPERTIES EXPORT_NAME app)
target_include_directories(loopsim_app PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<INSTALL_INTERFACE:include/loopsim>)
target_link_libraries(loopsim_app
  PUBLIC loopsim::core loopsim::image nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)
if(LOOPSIM_WITH_RENDER)
  target_sources(loopsim_app PRIVATE frame_writer.cpp)
  target_link_libraries(loopsim_app PUBLIC loopsim::render)
endif()
target_compile_definitions(loopsim_app PUBLIC $<BUILD_INTERFACE:LOOPSIM_WITH_RENDER=$<BOOL:${LOOPSIM_WITH_RENDER}>>)
