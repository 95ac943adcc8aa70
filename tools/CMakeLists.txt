add_executable(loopsim
  loopsim/main.cpp
  loopsim/check.cpp
  loopsim/run.cpp
  loopsim/render.cpp
  loopsim/sweep.cpp
  loopsim/stop_signals.cpp
  loopsim/kc.cpp
)
target_link_libraries(loopsim PRIVATE loopsim::app loopsim::core loopsim::image CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(loopsim PRIVATE LOOPSIM_VERSION="${PROJECT_VERSION}")
set_target_properties(loopsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Benchmarks (Google Benchmark): tools/bench runs them and prints the README's table.
find_package(benchmark QUIET)
if(benchmark_FOUND AND LOOPSIM_BUILD_BENCHMARKS)
  add_executable(loopsim_bench bench/bench_solver.cpp)
  target_link_libraries(loopsim_bench PRIVATE loopsim::core benchmark::benchmark)
  set_target_properties(loopsim_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

# The J-turn by stage (constraints, forces, factorize, solve, projection).
if(benchmark_FOUND AND LOOPSIM_BUILD_BENCHMARKS)
  add_executable(loopsim_bench_vehicle bench/bench_vehicle.cpp)
  target_link_libraries(loopsim_bench_vehicle PRIVATE loopsim::core benchmark::benchmark)
  target_compile_definitions(loopsim_bench_vehicle PRIVATE LOOPSIM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  set_target_properties(loopsim_bench_vehicle PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

# Renderer benchmarks: ms per frame by stage (draw, readback, PNG encoding).
if(benchmark_FOUND AND LOOPSIM_BUILD_BENCHMARKS AND LOOPSIM_WITH_RENDER)
  add_executable(loopsim_bench_render bench/bench_render.cpp)
  target_link_libraries(loopsim_bench_render PRIVATE loopsim::render benchmark::benchmark)
  target_compile_definitions(loopsim_bench_render PRIVATE LOOPSIM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  set_target_properties(loopsim_bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
