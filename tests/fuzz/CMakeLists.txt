# libFuzzer targets (LOOPSIM_FUZZ: clang, ASan + UBSan). Each also runs as a ctest smoke test: a
# fixed seed and a fixed number of inputs from the seed corpus (the example models and scenes and
# the bad-input test data), so that the suite stays deterministic; tools/fuzz runs long campaigns.
set(LOOPSIM_FUZZ_RUNS 4000 CACHE STRING "Inputs per fuzz target in the ctest smoke run")
foreach(target fuzz_urdf fuzz_scene)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE loopsim::core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/${target}_corpus)
  # New inputs go to the first folder, emptied before each run (the seeds stay as they are).
  add_test(NAME Fuzz.${target}_smoke
           COMMAND sh -c "rm -rf '${corpus}' && mkdir -p '${corpus}' && exec \"$0\" \"$@\""
                   $<TARGET_FILE:${target}> -seed=1 -runs=${LOOPSIM_FUZZ_RUNS} -max_len=8192 -timeout=10
                   -rss_limit_mb=2048 ${corpus} ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/tests/data)
endforeach()
