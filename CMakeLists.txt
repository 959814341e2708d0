cmake_minimum_required(VERSION 3.25)
project(hybridsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HYBRIDSIM_BUILD_TESTS "Build the test suite" ON)
option(HYBRIDSIM_BUILD_BENCH "Build the benchmarks" ON)
option(HYBRIDSIM_BUILD_FUZZ "Build the libFuzzer targets (clang; the asan preset, tools/run-fuzz)" OFF)
option(HYBRIDSIM_BUILD_PYTHON "Build the Python module (pybind11) when pybind11 and Python 3 are found" ON)
# With the tests: every public header compiled alone, so each is self-contained
# (tests/CMakeLists.txt: 50 one-line files, about 60 s of compile time, 30 s of a clean
# build on 2 idle cores). The sanitizer presets leave it to the release build.
option(HYBRIDSIM_CHECK_HEADERS "Compile each public header alone (with HYBRIDSIM_BUILD_TESTS)" ON)
# Unity batches: each layer's and the tests' files compiled a few to a translation unit, so
# the heavy headers (Eigen, nlohmann/json, CLI11, gtest) are parsed and their templates
# instantiated once per batch instead of once per file. A clean release build on the 2-core
# VM: 470 s file by file, 271 s in batches of 8, 192 s in batches of 16. Files keep
# file-local names unique within their target for this (the debug preset builds file by
# file, so a missing include still shows there).
option(HYBRIDSIM_UNITY_BUILD "Compile the library layers and the tests in unity batches" ON)
set(HYBRIDSIM_UNITY_BATCH 16 CACHE STRING "Files per unity batch (HYBRIDSIM_UNITY_BUILD)")
if(HYBRIDSIM_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE ${HYBRIDSIM_UNITY_BATCH})
endif()

include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
include(cmake/Lcm.cmake)

include(cmake/Layers.cmake)
hybridsim_read_layers(${PROJECT_SOURCE_DIR}/src/layers.txt)
foreach(layer ${HYBRIDSIM_LAYERS})
  add_subdirectory(src/${layer})
endforeach()

# The umbrella: every layer, for the tests, the benches and whoever wants all of it
# (installed as hybridsim::hybridsim).
add_library(hybridsim_lib INTERFACE)
add_library(hybridsim::hybridsim ALIAS hybridsim_lib)
set_target_properties(hybridsim_lib PROPERTIES EXPORT_NAME hybridsim)
foreach(layer ${HYBRIDSIM_LIBRARY_LAYERS})
  target_link_libraries(hybridsim_lib INTERFACE hybridsim_${layer})
endforeach()

include(cmake/Install.cmake)
set(HYBRIDSIM_PYTHON_MODULE OFF)  # ON when cmake/Python.cmake builds it
if(HYBRIDSIM_BUILD_PYTHON)
  include(cmake/Python.cmake)
endif()

if(HYBRIDSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HYBRIDSIM_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
if(HYBRIDSIM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
