// hybridsim._hybridsim: the command line, in-process. The Python package (hybridsim/
// __init__.py) turns keyword arguments into flags, calls cli() and reads the --json and
// --csv files the command wrote: one code path with the executable, nothing re-implemented.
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

#include "cli_main.hpp"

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

PYBIND11_MODULE(_hybridsim, m) {
  m.doc() = "hybridsim's command line run in-process (use the hybridsim package, not this module)";
  m.def("cli", &cli, py::arg("args"),
        "Runs `hybridsim ARGS...` in this process; returns (exit code, stdout text, stderr text).");
  m.attr("__version__") = HYBRIDSIM_VERSION;
}
