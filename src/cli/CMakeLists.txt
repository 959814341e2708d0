# The command-line program: the top layer, an executable over the whole library. The
# commands are a static library (hybridsim_cli) so that the Python module runs the very
# same code in-process (run_cli, cli_main.hpp); the executable is main.cpp over it.
add_library(hybridsim_cli STATIC
  analysis_report.cpp analyze_command.cpp cli_main.cpp commands.cpp digital_command.cpp fmu_command.cpp frequency_options.cpp
  help_formatter.cpp json_output.cpp
  lcm_options.cpp loop_options.cpp output_file.cpp plant_command.cpp plotting.cpp progress_sink.cpp realtime_options.cpp
  require_command.cpp run_plot.cpp
  require_loop.cpp run_command.cpp run_outcome.cpp sweep_command.cpp sweep_loop.cpp theory_command.cpp
  unknown_argument.cpp empty_value.cpp)
target_compile_definitions(hybridsim_cli PRIVATE HYBRIDSIM_VERSION="${PROJECT_VERSION}")
target_compile_options(hybridsim_cli PRIVATE -Wall -Wextra -Wpedantic)
target_include_directories(hybridsim_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(dep ${HYBRIDSIM_LAYER_DEPS_cli})
  target_link_libraries(hybridsim_cli PUBLIC hybridsim_${dep})
endforeach()
target_link_libraries(hybridsim_cli PUBLIC CLI11::CLI11)
hybridsim_position_independent(hybridsim_cli)

add_executable(hybridsim main.cpp)
target_compile_options(hybridsim PRIVATE -Wall -Wextra -Wpedantic)
target_link_libraries(hybridsim PRIVATE hybridsim_cli)
# At the top of the build tree, where the README, the tools and the plot-sweep look-up
# (sweep_command.cpp) expect it.
set_target_properties(hybridsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS hybridsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The man page, made from the tool's own --help and --version by help2man (tools/install-deps
# installs it; without it there is no man page and the build says so). Not in the sanitizer
# builds, which are for the tests.
find_program(HYBRIDSIM_HELP2MAN help2man)
if(HYBRIDSIM_HELP2MAN AND NOT "${CMAKE_CXX_FLAGS}" MATCHES "-fsanitize")
  set(_man ${CMAKE_BINARY_DIR}/hybridsim.1)
  add_custom_command(
    OUTPUT ${_man}
    COMMAND ${CMAKE_COMMAND} -E env LCM_DEFAULT_URL=memq:// ${HYBRIDSIM_HELP2MAN} --no-info
            --name "real-time hybrid-loop emulator and its frame-rate theory" "--help-option=help all"
            --output ${_man} $<TARGET_FILE:hybridsim>
    DEPENDS hybridsim
    COMMENT "hybridsim.1 (help2man)"
    VERBATIM)
  add_custom_target(hybridsim_man ALL DEPENDS ${_man})
  install(FILES ${_man} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
elseif(NOT HYBRIDSIM_HELP2MAN)
  message(STATUS "hybridsim: help2man not found (tools/install-deps): no man page")
endif()
