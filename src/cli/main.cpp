// hybridsim: the command-line front end. The command line itself is run_cli (cli_main.cpp),
// which the Python module calls too; subcommands live in their own files.
#include <string>
#include <vector>

#include "cli_main.hpp"

int main(int argc, char** argv) {
  return hybridsim::cli::run_cli(std::vector<std::string>(argv + 1, argv + argc), argv[0]);
}
