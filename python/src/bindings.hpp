#pragma once
// The parts of the extension module hybridsim._hybridsim, one file each (module.cpp calls
// them in order): the loop type, the studies (theory, run, require, sweep), the LCM log
// reader.
#include <pybind11/pybind11.h>

namespace hybridsim::python {

void bind_errors(pybind11::module_& m);
void bind_loop(pybind11::module_& m);
void bind_study(pybind11::module_& m);
void bind_log(pybind11::module_& m);

}  // namespace hybridsim::python
