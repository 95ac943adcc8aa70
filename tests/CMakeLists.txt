include(GoogleTest)

# One helper adds a gtest executable; model and data folders arrive as compile definitions.
function(loopsim_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE loopsim::core GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    LOOPSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    LOOPSIM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
    LOOPSIM_SHARED_DIR="${LOOPSIM_SHARED_DIR}"
    LOOPSIM_EXE="$<TARGET_FILE:loopsim>"
    LOOPSIM_WITH_RENDER=$<BOOL:${LOOPSIM_WITH_RENDER}>)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

loopsim_add_test(test_parse parse/test_urdf_spellings.cpp parse/test_urdf_errors.cpp parse/test_resource_path.cpp
  parse/test_closures.cpp)
loopsim_add_test(test_scene parse/test_scene.cpp)
loopsim_add_test(test_integrators solver/test_integrators.cpp)
loopsim_add_test(test_model model/test_merge.cpp model/test_rows.cpp)
loopsim_add_test(test_dynamics dynamics/test_constraints.cpp dynamics/test_effects.cpp dynamics/test_force_element_table.cpp
  dynamics/test_joint_springs.cpp)
loopsim_add_test(test_vehicle_math dynamics/test_vehicle_math.cpp)
loopsim_add_test(test_force_elements dynamics/test_force_elements.cpp)
loopsim_add_test(test_vehicle_inputs parse/test_vehicle_inputs.cpp)
loopsim_add_test(test_solver solver/test_mobility.cpp)
loopsim_add_test(test_kkt_block solver/test_kkt_block.cpp)
target_include_directories(test_kkt_block PRIVATE ${PROJECT_SOURCE_DIR}/tools/bench)  # chain_models.hpp: the benchmarks' models
loopsim_add_test(test_sim sim/test_simulation.cpp sim/test_stepping.cpp)
loopsim_add_test(test_adams benchmarks/test_adams.cpp)
loopsim_add_test(test_iftomm benchmarks/test_iftomm.cpp)
loopsim_add_test(test_jturn vehicle/test_jturn.cpp)
loopsim_add_test(test_kc vehicle/test_kc.cpp)
loopsim_add_test(test_hard_cases hard_cases/test_hard_cases.cpp)
add_dependencies(test_hard_cases loopsim)
# The renderer's tests only with it; the tests that draw frames through the CLI skip without it
# (test::kRenderBuilt).
if(LOOPSIM_WITH_RENDER)
  loopsim_add_test(test_render render/test_draw_list.cpp render/test_renderer.cpp render/test_golden.cpp)
  target_link_libraries(test_render PRIVATE loopsim::render)
endif()
loopsim_add_test(test_plot render/test_plot.cpp)
target_link_libraries(test_plot PRIVATE loopsim::image)
loopsim_add_test(test_cli cli/test_check.cpp cli/test_run.cpp cli/test_sweep.cpp cli/test_closures_cli.cpp
  cli/test_study.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli loopsim)
loopsim_add_test(test_app app/test_run_summary.cpp app/test_run_scene.cpp app/test_sweep_plan.cpp app/test_sweep_collect.cpp
  app/test_frame_writer.cpp)
target_link_libraries(test_app PRIVATE loopsim::app)
loopsim_add_test(test_robustness cli/test_robustness.cpp)
target_link_libraries(test_robustness PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_robustness loopsim)
if(LOOPSIM_FUZZ)
  add_subdirectory(fuzz)
endif()
# The sweep plan through a real single-node Slurm (tools/slurm-local); skipped, with Slurm's reason,
# where its daemons cannot start.
add_test(NAME slurm_sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_slurm.sh $<TARGET_FILE:loopsim> ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/tools)
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400)
# src/'s folders include only the folders below them (the order in src/CMakeLists.txt).
find_program(LOOPSIM_PYTHON3 python3)
if(LOOPSIM_PYTHON3)
  add_test(NAME folder_layers COMMAND ${LOOPSIM_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/check-layers)
endif()
# The Python module through pytest (tests/python), against the CLI and closed-form motions.
if(LOOPSIM_WITH_PYTHON)
  add_test(NAME python_api COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_api PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;LOOPSIM_EXE=$<TARGET_FILE:loopsim>;LOOPSIM_MODELS_DIR=${PROJECT_SOURCE_DIR}/models")
endif()
# cmake --install, then an outside project against the prefix (find_package and pkg-config), its
# CLI and its Python package.
if(LOOPSIM_WITH_PYTHON)
  set(loopsim_python_dir ${LOOPSIM_PYTHON_INSTALL_DIR})
endif()
# Not in the sanitizer build: its libraries need the sanitizer runtime in whatever links them.
if(NOT LOOPSIM_SANITIZE)
  add_test(NAME install_and_use COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${loopsim_python_dir})
  set_tests_properties(install_and_use PROPERTIES TIMEOUT 600)
endif()
