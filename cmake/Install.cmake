# `cmake --install BUILD --prefix P`: the executable, the layer libraries and their public
# headers, the LCM types (.lcm, generated C++ headers, the Java jar), the tools, the docs,
# the Python module (cmake/Python.cmake), and two ways to build against the library:
#   find_package(hybridsim)   lib/cmake/hybridsim: hybridsim::hybridsim (every layer) and
#                             hybridsim::<layer>; dependencies through find_dependency.
#   pkg-config hybridsim      lib/pkgconfig/hybridsim.pc (relocatable: paths from its own place).
# Layout and use: docs/library.md.
include(CMakePackageConfigHelpers)

set(HYBRIDSIM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/hybridsim CACHE STRING
    "Where the CMake package goes, relative to the prefix")
set(HYBRIDSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/hybridsim)
set(HYBRIDSIM_INSTALL_JAVADIR ${CMAKE_INSTALL_DATADIR}/java)

# The layers install themselves (hybridsim_layer, cmake/Layers.cmake) into this export set.
install(TARGETS hybridsim_lib hybridsim_lcm_types EXPORT hybridsimTargets)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/hybridsim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${HYBRIDSIM_LCM_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hybridsim)
install(FILES ${HYBRIDSIM_LCM_FILES} DESTINATION ${HYBRIDSIM_INSTALL_DATADIR}/lcm)
if(HYBRIDSIM_LCM_JAR)
  install(FILES ${HYBRIDSIM_LCM_JAR} DESTINATION ${HYBRIDSIM_INSTALL_JAVADIR})
endif()

install(EXPORT hybridsimTargets NAMESPACE hybridsim:: DESTINATION ${HYBRIDSIM_INSTALL_CMAKEDIR})
set(HYBRIDSIM_INSTALL_BINDIR ${CMAKE_INSTALL_BINDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hybridsimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/hybridsimConfig.cmake
  INSTALL_DESTINATION ${HYBRIDSIM_INSTALL_CMAKEDIR}
  PATH_VARS HYBRIDSIM_INSTALL_BINDIR HYBRIDSIM_INSTALL_DATADIR HYBRIDSIM_INSTALL_JAVADIR CMAKE_INSTALL_DOCDIR)
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/hybridsimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/hybridsimConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/hybridsimConfigVersion.cmake
        DESTINATION ${HYBRIDSIM_INSTALL_CMAKEDIR})

# pkg-config: the layers highest first (static libraries), then what the static ones use
# privately (SUNDIALS has no .pc: its directory and library names).
set(HYBRIDSIM_INSTALL_PKGCONFIGDIR ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
if(IS_ABSOLUTE "${HYBRIDSIM_INSTALL_PKGCONFIGDIR}")
  set(HYBRIDSIM_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
else()
  file(RELATIVE_PATH _rel /prefix/${HYBRIDSIM_INSTALL_PKGCONFIGDIR} /prefix)
  set(HYBRIDSIM_PC_PREFIX "\${pcfiledir}/${_rel}")
endif()
set(HYBRIDSIM_PC_LIBS)
set(_layers ${HYBRIDSIM_LIBRARY_LAYERS})
list(REVERSE _layers)
foreach(layer ${_layers})
  string(APPEND HYBRIDSIM_PC_LIBS " -lhybridsim_${layer}")
endforeach()
string(APPEND HYBRIDSIM_PC_LIBS " -L$<TARGET_LINKER_FILE_DIR:SUNDIALS::cvode_shared>")
foreach(lib cvode nvecserial sunmatrixdense sunlinsoldense sunnonlinsolfixedpoint)
  string(APPEND HYBRIDSIM_PC_LIBS " -lsundials_${lib}")
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/cmake/hybridsim.pc.in ${PROJECT_BINARY_DIR}/cmake/hybridsim.pc.configured @ONLY)
file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/cmake/hybridsim.pc INPUT ${PROJECT_BINARY_DIR}/cmake/hybridsim.pc.configured)
install(FILES ${PROJECT_BINARY_DIR}/cmake/hybridsim.pc DESTINATION ${HYBRIDSIM_INSTALL_PKGCONFIGDIR})

# Tools: lcm-spy with the types on bin; the plotting scripts where `sweep --plot` (and
# `run --plot`) look for them, share/hybridsim next to bin/..; the others beside them.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/hybridsim-spy DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/tools/hybridsim-completion.bash
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME hybridsim)
file(GLOB _plot_tools ${PROJECT_SOURCE_DIR}/tools/plot-*)
install(PROGRAMS ${_plot_tools} DESTINATION ${HYBRIDSIM_INSTALL_DATADIR})
foreach(tool paper-table rt-bench netns-run)
  if(EXISTS ${PROJECT_SOURCE_DIR}/tools/${tool})
    install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/${tool} DESTINATION ${HYBRIDSIM_INSTALL_DATADIR}/tools)
  endif()
endforeach()

# Docs (their examples: the loop files) and the example programs.
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${HYBRIDSIM_INSTALL_DATADIR}/examples
        PATTERN "__pycache__" EXCLUDE)
