# A program against the installed hybridsim (docs/library.md):
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-example && build-example/measured_vs_theory PREFIX/share/doc/hybridsim/examples/paper-loop.json
cmake_minimum_required(VERSION 3.25)
project(hybridsim_example LANGUAGES CXX)

find_package(hybridsim 0.1 REQUIRED)

add_executable(measured_vs_theory measured_vs_theory.cpp)
# Every layer, its headers, C++20 and the dependencies (SUNDIALS, LCM, ...).
target_link_libraries(measured_vs_theory PRIVATE hybridsim::hybridsim)
