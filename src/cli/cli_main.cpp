#include "cli_main.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "empty_value.hpp"
#include "help_formatter.hpp"
#include "unknown_argument.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

namespace {

std::vector<std::string> subcommand_names(const CLI::App& app) {
  std::vector<std::string> out;
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
    out.push_back(s->get_name());
  return out;
}

bool is_subcommand(const CLI::App& app, const std::string& name) {
  for (const std::string& s : subcommand_names(app))
    if (s == name) return true;
  return false;
}

// The parsed subcommand (run when none was named), for explaining what it did not expect.
const CLI::App* parsed_subcommand(const CLI::App& app) {
  for (const CLI::App* s : app.get_subcommands())
    if (s->parsed()) return s;
  return &app;
}

// `hybridsim --help`: what the tool does and its subcommands first (run's own 100 flags are
// `hybridsim run --help`); `all` adds every subcommand's help, for the man page.
std::string overview(const CLI::App& app, bool all) {
  std::string out = app.get_description() +
                    "\n\n"
                    "Usage: hybridsim [SUBCOMMAND] [OPTIONS]    without a SUBCOMMAND: run\n"
                    "       hybridsim SUBCOMMAND --help         that subcommand's options\n"
                    "       hybridsim help all                  every subcommand's options\n"
                    "\nSubcommands:\n";
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) {
    std::string name = s->get_name();
    name.resize(std::max<std::size_t>(name.size(), 10), ' ');
    out += "  " + name + s->get_description() + "\n";
  }
  out +=
      "\nExamples:\n"
      "  hybridsim --frame 1.6ms --update                          the paper's loop with rate updating, in "
      "real time\n"
      "  hybridsim theory --aT 0.1 --update                        its damping and frequency, no run\n"
      "  hybridsim require --freq 1Hz --zeta 0.2 --max-error 1%    the frame rate a loop needs\n"
      "  hybridsim sweep --loop docs/examples/two-modes.json --frame 1ms:20ms:x2 --no-measure\n"
      "Exit codes: 0 ok, 1 a run or a check failed (each subcommand's --help says which), 2 bad input.\n"
      "Documentation: README.md and docs/ (docs/loop-file.md: your own loop).\n";
  if (all)
    for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; }))
      out += "\n" + std::string(72, '-') + "\nhybridsim " + s->get_name() + "\n" + s->help();
  return out;
}

}  // namespace

int run_cli(const std::vector<std::string>& argv, std::string program) {
  CLI::App app{
      "hybridsim: real-time hybrid-loop emulator (analog CVODE plant, fixed-frame digital computer)"};
  app.require_subcommand(1);
  app.formatter(std::make_shared<HelpFormatter>());  // before the subcommands: they copy it
  app.set_version_flag("-V,--version", std::string("hybridsim ") + HYBRIDSIM_VERSION);
  Commands commands(app);

  // `hybridsim --frame 1.6ms` means `hybridsim run --frame 1.6ms`; `hybridsim help NAME`
  // means `hybridsim NAME --help`; `hybridsim --help` and `hybridsim help` print the overview.
  std::vector<std::string> args = argv;
  if (!args.empty() && args[0] == "help") {
    const bool named = args.size() > 1 && is_subcommand(app, args[1]);
    if (!named) {
      const bool all = args.size() > 1 && args[1] == "all";
      if (args.size() > 1 && !all) {
        std::fprintf(stderr, "hybridsim: error: help: no subcommand '%s' (see hybridsim --help)\n",
                     args[1].c_str());
        return 2;
      }
      return std::fputs(overview(app, all).c_str(), stdout) < 0 || std::fflush(stdout) != 0 ? 1 : 0;
    }
    args = {args[1], "--help"};
  }
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h"))
    return std::fputs(overview(app, false).c_str(), stdout) < 0 || std::fflush(stdout) != 0 ? 1 : 0;
  if (!args.empty() && !is_subcommand(app, args[0])) {
    if (const std::string typo = explain_unknown_subcommand(args[0], subcommand_names(app)); !typo.empty()) {
      std::fprintf(stderr, "hybridsim: error: %s (see hybridsim --help)\n", typo.c_str());
      return 2;
    }
  }
  if (args.empty() || (!is_subcommand(app, args[0]) && args[0] != "--version" && args[0] != "-V"))
    args.insert(args.begin(), "run");
  std::vector<char*> cargs{program.data()};
  for (auto& a : args) cargs.push_back(a.data());

  try {
    app.parse(static_cast<int>(cargs.size()), cargs.data());
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    const CLI::App* sub = parsed_subcommand(app);
    std::vector<std::string> after(args.begin() + (sub == &app ? 0 : 1), args.end());
    std::string why = explain_unexpected(*sub, after);
    if (why.empty()) why = e.what();
    std::fprintf(stderr, "hybridsim: error: %s\n", why.c_str());
    return 2;
  } catch (const CLI::ParseError& e) {
    try {
      refuse_empty_values(app);
    } catch (const InputError& empty) {
      std::fprintf(stderr, "hybridsim: error: %s\n", empty.what());
      return 2;
    }
    std::fprintf(stderr, "hybridsim: error: %s (see hybridsim --help)\n", e.what());
    return 2;
  }
  try {
    refuse_empty_values(app);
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
