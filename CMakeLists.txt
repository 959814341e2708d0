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

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
include(cmake/Lcm.cmake)

# Every translation unit of the library lives in src/lib; one file, one module.
file(GLOB HYBRIDSIM_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/lib/*.cpp)
add_library(hybridsim_lib ${HYBRIDSIM_LIB_SOURCES})
set_target_properties(hybridsim_lib PROPERTIES OUTPUT_NAME hybridsim)
target_include_directories(hybridsim_lib PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_options(hybridsim_lib PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(hybridsim_lib
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared)
target_link_libraries(hybridsim_lib PUBLIC hybridsim_lcm_types)

file(GLOB HYBRIDSIM_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(hybridsim ${HYBRIDSIM_CLI_SOURCES})
target_compile_definitions(hybridsim PRIVATE HYBRIDSIM_VERSION="${PROJECT_VERSION}")
target_compile_options(hybridsim PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(hybridsim PRIVATE hybridsim_lib CLI11::CLI11)

if(HYBRIDSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HYBRIDSIM_BUILD_BENCH)
  add_subdirectory(tests/bench)
endif()
