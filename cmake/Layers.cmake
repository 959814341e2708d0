# The layered library (src/layers.txt): one target per layer, hybridsim_<layer>, linked
# PUBLIC to the layers it lists, so a layer can use only what sits below it.
#   hybridsim_read_layers(FILE)  sets HYBRIDSIM_LAYERS (every layer, lowest first),
#                                HYBRIDSIM_LIBRARY_LAYERS (those but cli) and, per
#                                layer, HYBRIDSIM_LAYER_DEPS_<layer>.
#   hybridsim_layer(NAME SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
#                                in src/<NAME>/CMakeLists.txt: the layer's library.
function(hybridsim_read_layers file)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  file(STRINGS ${file} lines REGEX "^[a-z_]+:")
  set(layers)
  foreach(line ${lines})
    string(REGEX MATCH "^([a-z_]+):(.*)$" _ "${line}")
    set(name ${CMAKE_MATCH_1})
    string(STRIP "${CMAKE_MATCH_2}" deps)
    separate_arguments(deps UNIX_COMMAND "${deps}")
    list(APPEND layers ${name})
    set(HYBRIDSIM_LAYER_DEPS_${name} ${deps} PARENT_SCOPE)
  endforeach()
  set(HYBRIDSIM_LAYERS ${layers} PARENT_SCOPE)
  list(REMOVE_ITEM layers cli)
  set(HYBRIDSIM_LIBRARY_LAYERS ${layers} PARENT_SCOPE)
endfunction()

# The static libraries also go into the Python module (a shared object), so their code is
# position independent. Debian's compiler makes PIE code anyway; without semantic
# interposition (a shared object's own functions called directly, inlinable) the frame
# path compiles as before (docs/library.md has the benchmark).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fno-semantic-interposition HYBRIDSIM_HAVE_NO_SEMANTIC_INTERPOSITION)
function(hybridsim_position_independent target)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(HYBRIDSIM_HAVE_NO_SEMANTIC_INTERPOSITION)
    target_compile_options(${target} PRIVATE -fno-semantic-interposition)
  endif()
endfunction()

function(hybridsim_layer name)
  cmake_parse_arguments(PARSE_ARGV 1 L "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS")
  add_library(hybridsim_${name} ${L_SOURCES})
  add_library(hybridsim::${name} ALIAS hybridsim_${name})
  # Installed and exported as hybridsim::<layer> (cmake/Install.cmake).
  set_target_properties(hybridsim_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(hybridsim_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(hybridsim_${name} PRIVATE -Wall -Wextra -Wpedantic)
  # The public headers are C++20: a program built against the installed package gets it too.
  target_compile_features(hybridsim_${name} PUBLIC cxx_std_20)
  hybridsim_position_independent(hybridsim_${name})
  foreach(dep ${HYBRIDSIM_LAYER_DEPS_${name}})
    if(dep STREQUAL "lcm")
      target_link_libraries(hybridsim_${name} PUBLIC hybridsim_lcm_types)
    else()
      target_link_libraries(hybridsim_${name} PUBLIC hybridsim_${dep})
    endif()
  endforeach()
  target_link_libraries(hybridsim_${name} PUBLIC ${L_PUBLIC_LIBS} PRIVATE ${L_PRIVATE_LIBS})
  install(TARGETS hybridsim_${name} EXPORT hybridsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()
