#pragma once
// The whole command line as one call, shared by the executable (main.cpp) and the Python
// module (python/module.cpp), so that both run exactly the same code.
#include <string>
#include <vector>

namespace hybridsim::cli {

/// Parses `args` (argv without the program name) as `hybridsim` does, runs the command and
/// returns its exit code: 0 ok, 1 the run failed, 2 bad input. Messages go where the
/// executable writes them (errors "hybridsim: error: ..." to stderr, --help to stdout);
/// `program` is the name --help shows in its usage line.
int run_cli(const std::vector<std::string>& args, std::string program = "hybridsim");

}  // namespace hybridsim::cli
