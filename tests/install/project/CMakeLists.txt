# An outside project built against an installed loopsim (tests/install/test_install.sh).
cmake_minimum_required(VERSION 3.25)
project(uses_loopsim LANGUAGES CXX)
find_package(loopsim 0.1 REQUIRED)
add_executable(pendulum_steps main.cpp)
target_link_libraries(pendulum_steps PRIVATE loopsim::loopsim)
target_compile_features(pendulum_steps PRIVATE cxx_std_20)
