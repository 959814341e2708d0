// hybridsim._hybridsim: the extension under the Python package (hybridsim/__init__.py).
// The studies are bindings over the library's pipeline (study/); `cli` runs the command
// line in-process, for hybridsim.cli() only.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "cli_main.hpp"
#include "hybridsim/spec/errors.hpp"

namespace py = pybind11;

namespace {

// Sends file descriptor `fd` to an anonymous temporary file until text() is called, so that
// what the command writes to stdout/stderr (its messages) can be handed back to Python.
class Capture {
 public:
  explicit Capture(int fd) : fd_(fd) {
    tmp_ = std::tmpfile();
    if (!tmp_)
      throw std::runtime_error(std::string("hybridsim: cannot create a temporary file: ") +
                               std::strerror(errno));
    saved_ = ::dup(fd_);
    if (saved_ < 0 || ::dup2(::fileno(tmp_), fd_) < 0) {
      const int e = errno;
      if (saved_ >= 0) ::close(saved_);
      std::fclose(tmp_);
      throw std::runtime_error(std::string("hybridsim: cannot redirect output: ") + std::strerror(e));
    }
  }
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  ~Capture() { restore(); }

  /// Restores the descriptor and returns what was written to it.
  std::string text() {
    restore();
    std::string out;
    if (!tmp_) return out;
    std::rewind(tmp_);
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, tmp_)) > 0) out.append(buf, n);
    std::fclose(tmp_);
    tmp_ = nullptr;
    return out;
  }

 private:
  void restore() {
    if (saved_ < 0) return;
    ::dup2(saved_, fd_);
    ::close(saved_);
    saved_ = -1;
  }
  int fd_;
  int saved_ = -1;
  std::FILE* tmp_ = nullptr;
};

void flush_all() {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(stdout);
  std::fflush(stderr);
}

// One command at a time: the redirections are process-wide.
std::mutex g_cli_mutex;

std::tuple<int, std::string, std::string> cli(const std::vector<std::string>& args) {
  py::gil_scoped_release nogil;
  std::lock_guard<std::mutex> lock(g_cli_mutex);
  flush_all();
  Capture out(1), err(2);
  int rc = 0;
  try {
    rc = hybridsim::cli::run_cli(args);
  } catch (const std::exception& e) {  // run_cli maps errors to codes; this is a last resort
    std::fprintf(stderr, "hybridsim: error: %s\n", e.what());
    rc = 1;
  }
  flush_all();
  std::string o = out.text();
  std::string e = err.text();
  return {rc, std::move(o), std::move(e)};
}

}  // namespace

namespace hybridsim::python {

void bind_errors(py::module_& m) {
  // InputError is a ValueError (bad input: the CLI's exit 2); RunError both a ValueError and
  // a RuntimeError, as the package's RunError always was (a failed run: exit 1).
  static py::exception<InputError> input(m, "InputError", PyExc_ValueError);
  py::object bases = py::make_tuple(py::handle(PyExc_ValueError), py::handle(PyExc_RuntimeError));
  static py::object run = py::reinterpret_steal<py::object>(
      PyErr_NewException("hybridsim._hybridsim.RunError", bases.ptr(), nullptr));
  m.attr("RunError") = run;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input.ptr(), e.what());
    } catch (const hybridsim::RunError& e) {
      PyErr_SetString(run.ptr(), e.what());
    }
  });
}

}  // namespace hybridsim::python

PYBIND11_MODULE(_hybridsim, m) {
  m.doc() = "hybridsim's engine (use the hybridsim package, not this module)";
  hybridsim::python::bind_errors(m);
  hybridsim::python::bind_loop(m);
  hybridsim::python::bind_study(m);
  hybridsim::python::bind_log(m);
  m.def("cli", &cli, py::arg("args"),
        "Runs `hybridsim ARGS...` in this process; returns (exit code, stdout text, stderr text).");
  m.attr("__version__") = HYBRIDSIM_VERSION;
}
