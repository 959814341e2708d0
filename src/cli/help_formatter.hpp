#pragma once
// The layout of every subcommand's --help: a flag's value as a word (FILE, N), with no
// validator text glued to it ("INT:POSITIVE", "UINT:UINT in [16 - 16777216]"), and what it
// cannot be given with said in words after its description, not as "Excludes:" beside it.
#include <string>

#include <CLI/CLI.hpp>

namespace hybridsim::cli {

/// CLI11's formatter with hybridsim's wording of a flag's value and exclusions.
class HelpFormatter : public CLI::Formatter {
 public:
  HelpFormatter();
  std::string make_option_opts(const CLI::Option* opt) const override;
  std::string make_option_desc(const CLI::Option* opt) const override;
};

}  // namespace hybridsim::cli
