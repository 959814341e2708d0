# The Python module `hybridsim` (python/, docs/python.md), built when pybind11 and the
# Python 3 headers are found: a package whose extension _hybridsim runs the command line
# in-process (run_cli), so Python gets exactly what the CLI computes.
#   build tree:  ${CMAKE_BINARY_DIR}/python/hybridsim   (PYTHONPATH=${CMAKE_BINARY_DIR}/python)
#   installed:   PREFIX/${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim (the interpreter's platlib, below)
#   pip:         `pip install --no-build-isolation .` (setup.py: this file, the module only)
# A sanitizer build's module cannot be loaded by an uninstrumented python3 (the sanitizer
# runtime must come first), so those builds leave it out.
if("${CMAKE_CXX_FLAGS}" MATCHES "-fsanitize")
  message(STATUS "hybridsim: sanitizer build: the Python module is not built")
  set(HYBRIDSIM_PYTHON_MODULE OFF)
  return()
endif()

# The interpreter: -DPython3_EXECUTABLE=..., else the first of python3 on PATH and
# /usr/bin/python3 that has numpy (Debian's python3-numpy and pybind11-dev belong to
# /usr/bin/python3; PATH may hold another, e.g. pyenv's).
if(NOT Python3_EXECUTABLE)
  find_program(_hybridsim_path_python3 python3)
  foreach(_py ${_hybridsim_path_python3} /usr/bin/python3)
    execute_process(COMMAND ${_py} -c "import numpy" RESULT_VARIABLE _no_numpy OUTPUT_QUIET ERROR_QUIET)
    if(EXISTS ${_py} AND NOT _no_numpy)
      set(Python3_EXECUTABLE ${_py} CACHE FILEPATH "The Python 3 of the hybridsim module and its tests")
      break()
    endif()
  endforeach()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "hybridsim: pybind11 or the Python 3 headers not found (Debian pybind11-dev, python3-dev): "
                 "the Python module is not built")
  set(HYBRIDSIM_PYTHON_MODULE OFF)
  return()
endif()
set(HYBRIDSIM_PYTHON_MODULE ON)

# Where `cmake --install` puts the package, relative to the prefix: the interpreter's own
# platlib (its sysconfig), computed here with Python3_EXECUTABLE for CMAKE_INSTALL_PREFIX.
# When the prefix is the one the interpreter installs into by default (sysconfig's "data"
# path: /usr/local for Debian's /usr/bin/python3, sys.prefix for a venv or pyenv), that is
# the directory it reads, e.g. lib/python3.11/dist-packages under /usr/local on Debian.
# Any other prefix gets the standard layout, lib/pythonX.Y/site-packages (as Debian's
# distutils and a venv have it), which the interpreter reads with PYTHONPATH or
# site.addsitedir. The relative path applies to `cmake --install --prefix P` as well.
# -DHYBRIDSIM_PYTHON_INSTALL_DIR=... (relative to the prefix) overrides it.
#
# A build tree configured before this kept the old default (site-packages) in its cache,
# under the old help text: that was no choice of the user's, so it is dropped.
get_property(_help CACHE HYBRIDSIM_PYTHON_INSTALL_DIR PROPERTY HELPSTRING)
if(_help STREQUAL "Where the Python package goes, relative to the prefix (PYTHONPATH=PREFIX/this)")
  unset(HYBRIDSIM_PYTHON_INSTALL_DIR CACHE)
endif()
set(HYBRIDSIM_PYTHON_INSTALL_DIR "" CACHE STRING
    "Where the Python package goes, relative to the prefix (empty: the interpreter's platlib for CMAKE_INSTALL_PREFIX)")
if(HYBRIDSIM_PYTHON_INSTALL_DIR)
  set(HYBRIDSIM_PYTHON_INSTALLED_DIR ${HYBRIDSIM_PYTHON_INSTALL_DIR})
else()
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c [=[
import os, sys, sysconfig
prefix = os.path.normpath(sys.argv[1])
if os.path.normpath(sysconfig.get_path("data")) == prefix:
    platlib = sysconfig.get_path("platlib")
else:
    scheme = "posix_prefix" if os.name == "posix" else sysconfig.get_default_scheme()
    platlib = sysconfig.get_path("platlib", scheme, vars={"base": prefix, "platbase": prefix})
print(os.path.relpath(platlib, prefix), end="")
]=] ${CMAKE_INSTALL_PREFIX}
    OUTPUT_VARIABLE HYBRIDSIM_PYTHON_INSTALLED_DIR RESULT_VARIABLE _platlib_failed)
  if(_platlib_failed OR HYBRIDSIM_PYTHON_INSTALLED_DIR STREQUAL "" OR HYBRIDSIM_PYTHON_INSTALLED_DIR MATCHES "^\\.\\.")
    message(FATAL_ERROR "hybridsim: no platlib under ${CMAKE_INSTALL_PREFIX} from ${Python3_EXECUTABLE} "
                        "('${HYBRIDSIM_PYTHON_INSTALLED_DIR}'): set -DHYBRIDSIM_PYTHON_INSTALL_DIR=...")
  endif()
endif()
message(STATUS "hybridsim: the Python package installs into PREFIX/${HYBRIDSIM_PYTHON_INSTALLED_DIR}")
set(HYBRIDSIM_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python)
set(_pkg ${HYBRIDSIM_PYTHON_BUILD_DIR}/hybridsim)

pybind11_add_module(hybridsim_python MODULE NO_EXTRAS
  ${PROJECT_SOURCE_DIR}/python/src/module.cpp ${PROJECT_SOURCE_DIR}/python/src/loop_binding.cpp
  ${PROJECT_SOURCE_DIR}/python/src/study_binding.cpp ${PROJECT_SOURCE_DIR}/python/src/log_binding.cpp)
set_target_properties(hybridsim_python PROPERTIES OUTPUT_NAME _hybridsim LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_compile_options(hybridsim_python PRIVATE -Wall -Wextra)
target_compile_definitions(hybridsim_python PRIVATE HYBRIDSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(hybridsim_python PRIVATE hybridsim_cli)

# The package's Python sources, copied into the build tree on every build that changes them.
file(GLOB _py_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/hybridsim/*.py)
set(_py_copies)
foreach(_src ${_py_sources})
  get_filename_component(_name ${_src} NAME)
  add_custom_command(OUTPUT ${_pkg}/${_name}
    COMMAND ${CMAKE_COMMAND} -E copy ${_src} ${_pkg}/${_name}
    DEPENDS ${_src} VERBATIM)
  list(APPEND _py_copies ${_pkg}/${_name})
endforeach()
# The LCM message types (tools/gen-python-lcm), the subpackage hybridsim.lcmtypes.
file(GLOB _py_lcmtypes CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/hybridsim/lcmtypes/*.py)
foreach(_src ${_py_lcmtypes})
  get_filename_component(_name ${_src} NAME)
  add_custom_command(OUTPUT ${_pkg}/lcmtypes/${_name}
    COMMAND ${CMAKE_COMMAND} -E copy ${_src} ${_pkg}/lcmtypes/${_name}
    DEPENDS ${_src} VERBATIM)
  list(APPEND _py_copies ${_pkg}/lcmtypes/${_name})
endforeach()
add_custom_target(hybridsim_python_sources ALL DEPENDS ${_py_copies})
add_dependencies(hybridsim_python hybridsim_python_sources)

# Where the module finds the plotting tools: the source tree's from the build tree, the
# prefix's share/hybridsim once installed (relative, so a moved prefix still works).
file(WRITE ${_pkg}/_paths.py
     "# Generated by cmake/Python.cmake (build tree).\nDATA_DIR = r\"${PROJECT_SOURCE_DIR}/tools\"\n")
file(RELATIVE_PATH _to_data /prefix/${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim /prefix/${HYBRIDSIM_INSTALL_DATADIR})
file(WRITE ${CMAKE_BINARY_DIR}/cmake/install_paths.py
     "# Generated by cmake/Python.cmake (installed): share/hybridsim relative to this package.\n"
     "import os\n\nDATA_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), r\"${_to_data}\"))\n")

install(TARGETS hybridsim_python LIBRARY DESTINATION ${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim)
install(FILES ${_py_sources} DESTINATION ${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim)
install(FILES ${_py_lcmtypes} DESTINATION ${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim/lcmtypes)
install(FILES ${CMAKE_BINARY_DIR}/cmake/install_paths.py DESTINATION ${HYBRIDSIM_PYTHON_INSTALLED_DIR}/hybridsim
        RENAME _paths.py)
