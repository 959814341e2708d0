// hybridsim: the command-line front end. The command line itself is run_cli (cli_main.cpp),
// which the Python module calls too; subcommands live in their own files.
#include <signal.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "cli_main.hpp"

int main(int argc, char** argv) {
  // A reader that went away (`run --csv - | head -1`) is a failed write of that output, reported
  // and counted like a full disk; the others are still written (issue 26, item 9). SIGPIPE's
  // default killed the process with a 0-byte --json .partial left behind.
  ::signal(SIGPIPE, SIG_IGN);
  const int rc = hybridsim::cli::run_cli(std::vector<std::string>(argv + 1, argv + argc), argv[0]);
  // A report that could not be written (a full disk, /dev/full) is a failed command: stdio
  // holds the error until the flush at exit, after the exit code would have been chosen.
  std::cout.flush();
  const bool cout_failed = !std::cout;
  errno = 0;
  const bool flush_failed = std::fflush(stdout) != 0;
  const int err = errno;
  if (flush_failed || std::ferror(stdout) || cout_failed) {
    std::fprintf(stderr, "hybridsim: error: writing the standard output failed%s%s\n", err ? ": " : "",
                 err ? std::strerror(err) : "");
    return rc == 0 ? 1 : rc;
  }
  return rc;
}
