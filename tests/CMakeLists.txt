find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB HYBRIDSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(hybridsim_tests ${HYBRIDSIM_TEST_SOURCES})
target_link_libraries(hybridsim_tests PRIVATE hybridsim_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(hybridsim_tests PRIVATE
  HYBRIDSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  HYBRIDSIM_CLI="$<TARGET_FILE:hybridsim>")
add_dependencies(hybridsim_tests hybridsim)
gtest_discover_tests(hybridsim_tests DISCOVERY_TIMEOUT 60)
