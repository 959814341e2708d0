#include "cli_main.hpp"

#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

namespace {

bool is_subcommand(const CLI::App& app, const std::string& name) {
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
    if (s->get_name() == name) return true;
  return false;
}

}  // namespace

int run_cli(const std::vector<std::string>& argv, std::string program) {
  CLI::App app{
      "hybridsim: real-time hybrid-loop emulator (analog CVODE plant, fixed-frame digital computer)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hybridsim ") + HYBRIDSIM_VERSION);
  Commands commands(app);

  // `hybridsim --frame 1.6ms` means `hybridsim run --frame 1.6ms`; `hybridsim help [NAME]`
  // means `hybridsim NAME --help` (run's help, the default, lists the subcommands).
  std::vector<std::string> args = argv;
  if (!args.empty() && args[0] == "help") {
    const bool named = args.size() > 1 && is_subcommand(app, args[1]);
    args = {named ? args[1] : "run", "--help"};
  }
  if (args.empty() || (!is_subcommand(app, args[0]) && args[0] != "--version"))
    args.insert(args.begin(), "run");
  std::vector<char*> cargs{program.data()};
  for (auto& a : args) cargs.push_back(a.data());

  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "hybridsim: error: %s (see hybridsim --help)\n", e.what());
    return 2;
  }
  try {
    return commands.execute();
  } catch (const InputError& e) {
    std::fprintf(stderr, "hybridsim: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hybridsim: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace hybridsim::cli
