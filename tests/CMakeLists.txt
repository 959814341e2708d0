find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB HYBRIDSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(hybridsim_tests ${HYBRIDSIM_TEST_SOURCES})
target_link_libraries(hybridsim_tests PRIVATE hybridsim_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(hybridsim_tests PRIVATE
  HYBRIDSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  HYBRIDSIM_CLI="$<TARGET_FILE:hybridsim>")
add_dependencies(hybridsim_tests hybridsim)
# LCM's default transport is UDP multicast on the host network, which no test may use:
# every test defaults to the in-process memq:// provider (udpm tests make their own
# network namespace and name their URL).
# Real-time runs (and the lcm-logger that must keep up with one at 10 kHz) measure this
# machine's scheduling: they run alone, not beside another test using the second core.
set(HYBRIDSIM_REALTIME_TESTS "Realtime.*:RealtimeCli.*:LcmUdpm.*:Hil*.*")
gtest_discover_tests(hybridsim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${HYBRIDSIM_REALTIME_TESTS}"
  PROPERTIES ENVIRONMENT "LCM_DEFAULT_URL=memq://")
gtest_discover_tests(hybridsim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${HYBRIDSIM_REALTIME_TESTS}"
  PROPERTIES ENVIRONMENT "LCM_DEFAULT_URL=memq://" RUN_SERIAL TRUE)

# The layering (src/layers.txt): no layer includes one above it; and the checker itself
# rejects a tree where one does.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Layers.IncludesFollowTheLayerOrder
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check-layers ${PROJECT_SOURCE_DIR})
add_test(NAME Layers.CheckerRejectsAnUpwardInclude
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check-layers ${CMAKE_CURRENT_SOURCE_DIR}/data/layers/breach)
# Every C++ file is as clang-format (.clang-format) makes it; skipped without clang-format.
add_test(NAME Format.SourcesAreClangFormatted COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format)
set_tests_properties(Format.SourcesAreClangFormatted PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(Layers.CheckerRejectsAnUpwardInclude PROPERTIES
  PASS_REGULAR_EXPRESSION "src/low/low.cpp:2: includes hybridsim/high/high.hpp: 'low' does not depend on 'high'")
