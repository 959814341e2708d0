# The command-line program: the top layer, an executable over the whole library.
add_executable(hybridsim
  analysis_report.cpp analyze_command.cpp commands.cpp digital_command.cpp frequency_options.cpp json_output.cpp
  lcm_options.cpp loop_options.cpp main.cpp output_file.cpp plant_command.cpp realtime_options.cpp require_command.cpp
  require_loop.cpp run_command.cpp run_outcome.cpp sweep_command.cpp sweep_loop.cpp theory_command.cpp)
target_compile_definitions(hybridsim PRIVATE HYBRIDSIM_VERSION="${PROJECT_VERSION}")
target_compile_options(hybridsim PRIVATE -Wall -Wextra -Wpedantic)
foreach(dep ${HYBRIDSIM_LAYER_DEPS_cli})
  target_link_libraries(hybridsim PRIVATE hybridsim_${dep})
endforeach()
target_link_libraries(hybridsim PRIVATE CLI11::CLI11)
# At the top of the build tree, where the README, the tools and the plot-sweep look-up
# (sweep_command.cpp) expect it.
set_target_properties(hybridsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
