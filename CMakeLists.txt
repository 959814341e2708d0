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
option(HYBRIDSIM_BUILD_FUZZ "Build the libFuzzer targets (clang; the fuzz preset)" OFF)
option(HYBRIDSIM_BUILD_PYTHON "Build the Python module (pybind11) when pybind11 and Python 3 are found" ON)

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
