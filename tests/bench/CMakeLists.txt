find_package(benchmark REQUIRED)
# Each bench links the lowest layer it needs: the core ones (spec to analysis) build and
# link without LCM, which these links show.
set(HYBRIDSIM_BENCH_LAYER_bench_table hybridsim_spec)
set(HYBRIDSIM_BENCH_LAYER_bench_emulator hybridsim_emulator)
set(HYBRIDSIM_BENCH_LAYER_bench_theory hybridsim_analysis)
set(HYBRIDSIM_BENCH_LAYER_bench_lcm hybridsim_lib)
set(HYBRIDSIM_BENCH_LAYER_bench_hil hybridsim_lib)
set(HYBRIDSIM_BENCH_LAYER_bench_study hybridsim_study)
foreach(name bench_table bench_emulator bench_theory bench_lcm bench_hil bench_study)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${HYBRIDSIM_BENCH_LAYER_${name}} benchmark::benchmark)
endforeach()
# bench_hil runs the hybridsim executable (the split loop's two processes).
target_compile_definitions(bench_hil PRIVATE HYBRIDSIM_CLI="$<TARGET_FILE:hybridsim>")
add_dependencies(bench_hil hybridsim)
# bench_emulator's FMU plant: the test FMUs (tests/fmi), when the tests are built.
if(TARGET hybridsim_fmu_paper2)
  target_compile_definitions(bench_emulator PRIVATE HYBRIDSIM_BENCH_FMU_DIR="${CMAKE_BINARY_DIR}/tests/fmi/fmus")
  add_dependencies(bench_emulator hybridsim_fmu_paper2 hybridsim_fmu_paper3)
endif()
