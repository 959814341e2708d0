# libFuzzer targets (HYBRIDSIM_BUILD_FUZZ, the `asan` preset: clang, the library built
# with -fsanitize=fuzzer-no-link,address,undefined). tools/run-fuzz builds and runs them
# over their seed corpora in corpus/<target>/ (docs/robustness.md).
foreach(target fuzz_table_csv fuzz_table_json fuzz_loop_file fuzz_units fuzz_lcm_log)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE hybridsim_lib)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_compile_definitions(fuzz_loop_file PRIVATE HYBRIDSIM_FUZZ_BASE_DIR="${PROJECT_SOURCE_DIR}/docs/examples")
