# The project's own test FMUs (FMI 2.0 and 3.0 Model Exchange), built from test_fmu.c and
# zipped at build time into ${HYBRIDSIM_TEST_FMU_DIR}: the paper's loop plant and a
# nonlinear one (duffing), and bad ones (no binary, malformed XML, event indicators,
# Co-Simulation only). Truncated archives are made by the tests from good ones.
set(HYBRIDSIM_TEST_FMU_DIR ${CMAKE_CURRENT_BINARY_DIR}/fmus PARENT_SCOPE)
set(_fmu_dir ${CMAKE_CURRENT_BINARY_DIR}/fmus)
set(_fmu_targets)

# One shared library: plant header `model`, FMI `version`, export name `identifier`.
function(hybridsim_test_fmu_binary identifier model version)
  add_library(${identifier} MODULE test_fmu.c)
  target_compile_definitions(${identifier} PRIVATE FMI_VERSION=${version} MODEL_HEADER="${model}")
  target_compile_options(${identifier} PRIVATE -fvisibility=hidden -Wall -Wextra)
  set_target_properties(${identifier} PROPERTIES PREFIX "" UNITY_BUILD OFF C_STANDARD 11
                                                 LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/lib)
endfunction()

# NAME.fmu: modelDescription `xml` and, when `identifier` is given, its binary.
function(hybridsim_test_fmu name xml version identifier)
  set(stage ${CMAKE_CURRENT_BINARY_DIR}/stage/${name})
  if(version EQUAL 2)
    set(plat linux64)
  else()
    set(plat x86_64-linux)
  endif()
  set(cmds COMMAND ${CMAKE_COMMAND} -E rm -rf ${stage} COMMAND ${CMAKE_COMMAND} -E make_directory ${stage}
           COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${xml} ${stage}/modelDescription.xml)
  set(entries modelDescription.xml)
  set(deps ${CMAKE_CURRENT_SOURCE_DIR}/${xml})
  if(identifier)
    list(APPEND cmds COMMAND ${CMAKE_COMMAND} -E make_directory ${stage}/binaries/${plat}
         COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:${identifier}> ${stage}/binaries/${plat}/)
    list(APPEND entries binaries)
    list(APPEND deps ${identifier})
  endif()
  add_custom_command(OUTPUT ${_fmu_dir}/${name}.fmu ${cmds}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_fmu_dir}
    COMMAND ${CMAKE_COMMAND} -E chdir ${stage} ${CMAKE_COMMAND} -E tar cf ${_fmu_dir}/${name}.fmu --format=zip ${entries}
    DEPENDS ${deps} VERBATIM)
  add_custom_target(hybridsim_fmu_${name} ALL DEPENDS ${_fmu_dir}/${name}.fmu)
endfunction()

hybridsim_test_fmu_binary(HsPaper2 paper_plant.h 2)
hybridsim_test_fmu_binary(HsPaper3 paper_plant.h 3)
hybridsim_test_fmu_binary(HsDuffing2 duffing_plant.h 2)
hybridsim_test_fmu_binary(HsDuffing3 duffing_plant.h 3)
hybridsim_test_fmu(paper2 paper-fmi2.xml 2 HsPaper2)
hybridsim_test_fmu(paper3 paper-fmi3.xml 3 HsPaper3)
hybridsim_test_fmu(duffing2 duffing-fmi2.xml 2 HsDuffing2)
hybridsim_test_fmu(duffing3 duffing-fmi3.xml 3 HsDuffing3)
hybridsim_test_fmu(nobinary2 paper-fmi2.xml 2 "")
hybridsim_test_fmu(badxml2 badxml-fmi2.xml 2 HsPaper2)
hybridsim_test_fmu(events2 events-fmi2.xml 2 HsPaper2)
hybridsim_test_fmu(cosim3 cosim-fmi3.xml 3 HsPaper3)
add_custom_target(hybridsim_test_fmus DEPENDS hybridsim_fmu_paper2 hybridsim_fmu_paper3 hybridsim_fmu_duffing2
  hybridsim_fmu_duffing3 hybridsim_fmu_nobinary2 hybridsim_fmu_badxml2 hybridsim_fmu_events2 hybridsim_fmu_cosim3)
