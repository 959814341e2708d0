// hybridsim: the command-line front end. Subcommands live in their own files; this file
// only dispatches and maps errors to exit codes (2: bad input, 1: the run failed).
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hybridsim/spec/errors.hpp"

namespace {

bool is_subcommand(const char* a) {
  for (const char* s : {"run", "theory", "analyze", "sweep", "require", "help"})
    if (std::strcmp(a, s) == 0) return true;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // `hybridsim --frame 1.6ms` means `hybridsim run --frame 1.6ms`.
  std::vector<char*> args(argv, argv + argc);
  static char run_name[] = "run";
  if (argc < 2 || !is_subcommand(argv[1])) args.insert(args.begin() + 1, run_name);
  if (std::strcmp(args[1], "help") == 0) args[1] = run_name, args.push_back(const_cast<char*>("--help"));

  CLI::App app{"hybridsim: real-time hybrid-loop emulator (analog CVODE plant, fixed-frame digital computer)"};
  app.require_subcommand(1);
  hybridsim::cli::Commands commands(app);
  try {
    app.parse(static_cast<int>(args.size()), args.data());
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "hybridsim: error: %s (see hybridsim --help)\n", e.what());
    return 2;
  }
  try {
    return commands.execute();
  } catch (const hybridsim::InputError& e) {
    std::fprintf(stderr, "hybridsim: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hybridsim: error: %s\n", e.what());
    return 1;
  }
}
