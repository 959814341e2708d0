find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB HYBRIDSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# test_rt_no_alloc.cpp replaces the global operator new to count allocations on the
# real-time threads; clang's ThreadSanitizer runtime defines operator new itself (statically
# linked, not interposable), and counts its own allocations, so that test runs in the
# release and ASan builds only.
if("${CMAKE_CXX_FLAGS}" MATCHES "-fsanitize=thread")
  list(FILTER HYBRIDSIM_TEST_SOURCES EXCLUDE REGEX "/test_rt_no_alloc\\.cpp$")
endif()
add_executable(hybridsim_tests ${HYBRIDSIM_TEST_SOURCES})
# Compiled alone, outside the unity batches: a new file in a batch shifts the files after it
# into other batches, where their file-local helpers (same names in an anonymous namespace)
# collide.
set_source_files_properties(test_input_size_limits.cpp test_plant_link_faults.cpp test_stop_signals_waits.cpp
  test_fmu_loop.cpp test_hil_fmu.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_subdirectory(fmi)  # the test FMUs (HYBRIDSIM_TEST_FMU_DIR)
add_dependencies(hybridsim_tests hybridsim_test_fmus)
target_link_libraries(hybridsim_tests PRIVATE hybridsim_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(hybridsim_tests PRIVATE
  HYBRIDSIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  HYBRIDSIM_TEST_FMU_DIR="${HYBRIDSIM_TEST_FMU_DIR}" HYBRIDSIM_TEST_FMU_SRC="${CMAKE_CURRENT_SOURCE_DIR}/fmi"
  HYBRIDSIM_CLI="$<TARGET_FILE:hybridsim>")
add_dependencies(hybridsim_tests hybridsim)
# The headers most test files parse, parsed once per build: the test files are over half of
# each build's compile time, and CI builds them three times (release, ASan, TSan).
target_precompile_headers(hybridsim_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Dense> <algorithm>
  <cmath> <string> <vector>)
# Through a precompiled header GCC 12 no longer treats libstdc++ as a system header for
# -Wstringop-overflow, and reports its known false positive on `"s" + std::to_string(i)`
# (test_frame_plan.cpp, test_table_io.cpp) from inside char_traits.h.
target_compile_options(hybridsim_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-stringop-overflow>)
# LCM's default transport is UDP multicast on the host network, which no test may use:
# every test defaults to the in-process memq:// provider (udpm tests make their own
# network namespace and name their URL).
# Real-time runs (and the lcm-logger that must keep up with one at 10 kHz) measure this
# machine's scheduling: they run alone, not beside another test using the second core.
set(HYBRIDSIM_REALTIME_TESTS "Realtime.*:RealtimeCli.*:LcmUdpm.*:Hil*.*:StopSignals.*")
gtest_discover_tests(hybridsim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${HYBRIDSIM_REALTIME_TESTS}"
  PROPERTIES ENVIRONMENT "LCM_DEFAULT_URL=memq://")
gtest_discover_tests(hybridsim_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${HYBRIDSIM_REALTIME_TESTS}"
  PROPERTIES ENVIRONMENT "LCM_DEFAULT_URL=memq://" RUN_SERIAL TRUE)

# Every public header compiles alone (it includes what it uses), the umbrella header
# hybridsim/hybridsim.hpp too: one generated file per header, each its own translation unit
# (no unity batches, no precompiled header, which would hide a missing include). A check
# of the build, nothing to run; at -O0 the files cost little more than their parsing
# (HYBRIDSIM_CHECK_HEADERS=OFF leaves it out).
if(HYBRIDSIM_CHECK_HEADERS)
  file(GLOB_RECURSE HYBRIDSIM_PUBLIC_HEADERS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/hybridsim/*.hpp)
  set(_header_tus)
  foreach(header ${HYBRIDSIM_PUBLIC_HEADERS})
    string(REGEX REPLACE "[/.]" "_" _tu ${header})
    set(_tu ${CMAKE_CURRENT_BINARY_DIR}/header_alone/${_tu}.cpp)
    file(CONFIGURE OUTPUT ${_tu} CONTENT "// Generated (tests/CMakeLists.txt): ${header} alone.\n#include \"${header}\"\n")
    list(APPEND _header_tus ${_tu})
  endforeach()
  add_library(hybridsim_header_check OBJECT ${_header_tus})
  target_link_libraries(hybridsim_header_check PRIVATE hybridsim_lib)
  target_compile_options(hybridsim_header_check PRIVATE -O0 -Wall -Wextra -Wpedantic)
  set_target_properties(hybridsim_header_check PROPERTIES UNITY_BUILD OFF)
endif()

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
# The umbrella header (include/hybridsim/hybridsim.hpp) may include the library layers (its
# lines 4 and 5), not cli (line 6) nor the LCM types (line 7); no layer may include it.
add_test(NAME Layers.CheckerKeepsTheUmbrellaHeaderAboveTheLayers
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check-layers ${CMAKE_CURRENT_SOURCE_DIR}/data/layers/umbrella)
set_tests_properties(Layers.CheckerKeepsTheUmbrellaHeaderAboveTheLayers PROPERTIES
  PASS_REGULAR_EXPRESSION "src/low/low.cpp:2: includes hybridsim/hybridsim.hpp: the umbrella header is for programs.*include/hybridsim/hybridsim.hpp:6: includes hybridsim/cli/cli.hpp: the umbrella header includes the library layers only, not 'cli'.*include/hybridsim/hybridsim.hpp:7: includes hybridsim/run_t.hpp: the umbrella header includes the library layers only, not 'lcm'"
  FAIL_REGULAR_EXPRESSION "hybridsim.hpp:[45]:|high.hpp:|outside every layer folder")

# The bash completion (installed) offers the subcommands, each one's own flags and file
# names, against the built tool; the man page (help2man, when installed) has the flags.
add_test(NAME Completion.BashOffersSubcommandsFlagsAndFiles
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/completion/check-completion
          ${PROJECT_SOURCE_DIR}/tools/hybridsim-completion.bash $<TARGET_FILE:hybridsim>)
if(TARGET hybridsim_man)
  add_dependencies(hybridsim_tests hybridsim_man)
  add_test(NAME ManPage.NamesTheToolItsVersionAndItsFlags
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/package/check-man ${CMAKE_BINARY_DIR}/hybridsim.1 ${PROJECT_VERSION})
endif()

# The installed package as a user gets it (tests/package/check-install): cmake --install into
# a temporary prefix, examples/cpp built there with find_package(hybridsim), a one-file
# program with pkg-config, their figures checked against the paper's polynomials. The test
# installs what the build made, so the tests' build makes everything that is installed.
foreach(installed hybridsim_lcm_java hybridsim_python hybridsim_python_sources)
  if(TARGET ${installed})
    add_dependencies(hybridsim_tests ${installed})
  endif()
endforeach()
add_test(NAME Package.InstalledPrefixBuildsAndRunsTheExamples
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/package/check-install
          --build ${CMAKE_BINARY_DIR} --source ${PROJECT_SOURCE_DIR} --cxx ${CMAKE_CXX_COMPILER}
          --generator ${CMAKE_GENERATOR} "--launcher=${CMAKE_CXX_COMPILER_LAUNCHER}"
          "--cxx-flags=${CMAKE_CXX_FLAGS}" "--linker-flags=${CMAKE_EXE_LINKER_FLAGS}"
          --python-module ${HYBRIDSIM_PYTHON_MODULE} --python ${Python3_EXECUTABLE}
          --install-prefix ${CMAKE_INSTALL_PREFIX} "--python-install-dir=${HYBRIDSIM_PYTHON_INSTALL_DIR}")
set_tests_properties(Package.InstalledPrefixBuildsAndRunsTheExamples PROPERTIES TIMEOUT 300 LABELS package)

# `pip install --no-build-isolation --no-index SOURCE` into a fresh venv made with
# --system-site-packages (tests/package/check-pip): the module from the venv, from another
# directory, its theory against the paper's polynomial, the plotting tools as package data.
# pip's CMake build (setup.py, the module only) is kept in tests/pip between runs: the first
# run compiles the library once more (~200 CPU-seconds; 232-240 s measured on the 2-core VM
# while it was shared with other builds), later ones only what changed (13 s). It uses both
# cores, so it runs beside no other test. Sanitizer builds have no module (their presets exclude ^Package\.).
if(HYBRIDSIM_PYTHON_MODULE)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import setuptools, wheel, pip, ensurepip, venv"
                  RESULT_VARIABLE _no_pip OUTPUT_QUIET ERROR_QUIET)
  if(_no_pip)
    message(WARNING "hybridsim: python3-venv, python3-pip, python3-setuptools or python3-wheel missing "
                    "(tools/install-deps): Package.PipInstall is not run")
  else()
    add_test(NAME Package.PipInstall
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/package/check-pip --source ${PROJECT_SOURCE_DIR}
              --python ${Python3_EXECUTABLE} --version ${PROJECT_VERSION} --build-dir ${CMAKE_CURRENT_BINARY_DIR}/pip)
    set_tests_properties(Package.PipInstall PROPERTIES TIMEOUT 900 LABELS package PROCESSORS 2
      ENVIRONMENT "CMAKE_BUILD_PARALLEL_LEVEL=2")
  endif()
endif()

# An independent reference for the theory and the mode fit (tests/reference: mpmath at 60
# digits, derived from the paper, not from hybridsim's code) on a seeded random sample.
# Exit 77 (skipped) when mpmath or scipy is missing. A check of the numbers, so the release
# build's: under ASan it took 123 s alone (22 s in release), too near its timeout beside the
# other tests, and the sanitizers run the C++ reference tests (TheoryScaling) anyway.
if(NOT "${CMAKE_CXX_FLAGS}" MATCHES "-fsanitize")
  add_test(NAME Reference.TheoryAndFitAgainstIndependentFrameMap
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/reference/check.py
            --hybridsim $<TARGET_FILE:hybridsim> --theory 150 --run 30 --seed 20261217)
  set_tests_properties(Reference.TheoryAndFitAgainstIndependentFrameMap PROPERTIES
    TIMEOUT 200 SKIP_RETURN_CODE 77)
  # Loop files (reference/loop_map.py: their own frame map and continuation): every mode's
  # hybrid root of sweep/theory/run --mode to 1e-9 on the grid of reference/loop_grid.py
  # (linear and equations, 1-4 tables, stiff to 1e6, a split pair, an unstable operating
  # point), require on stiff and unstable loops, the principal root at a meeting.
  add_test(NAME Reference.LoopFilesAgainstIndependentFrameMap
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/reference/loop_check.py
            --hybridsim $<TARGET_FILE:hybridsim>)
  set_tests_properties(Reference.LoopFilesAgainstIndependentFrameMap PROPERTIES
    TIMEOUT 200 SKIP_RETURN_CODE 77)
endif()

# The Python module (tests/python, pytest), against the build tree's package and executable.
if(HYBRIDSIM_PYTHON_MODULE)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE _no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_no_pytest)
    message(WARNING "hybridsim: python3-pytest or python3-numpy missing (tools/install-deps): "
                    "the Python module's tests are not run")
  else()
    add_test(NAME Python.Module
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(Python.Module PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${HYBRIDSIM_PYTHON_BUILD_DIR};HYBRIDSIM_CLI=$<TARGET_FILE:hybridsim>;HYBRIDSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR};LCM_DEFAULT_URL=memq://")
    # The studies on a dask LocalCluster: it listens on TCP, so only inside a private network
    # namespace (skipped, 77, where one cannot be made).
    add_test(NAME Python.Studies
      COMMAND sh -c "\"$0\" true 2>/dev/null || { echo 'Python.Studies: skipped: cannot make a private network namespace (tools/netns-run needs root or CAP_SYS_ADMIN)'; exit 77; }; exec \"$0\" \"$@\""
              ${PROJECT_SOURCE_DIR}/tools/netns-run ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/python/test_study_cluster.py)
    set_tests_properties(Python.Studies PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT
      "PYTHONPATH=${HYBRIDSIM_PYTHON_BUILD_DIR};HYBRIDSIM_CLI=$<TARGET_FILE:hybridsim>;HYBRIDSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endif()
