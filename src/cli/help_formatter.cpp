#include "help_formatter.hpp"

#include <set>
#include <string>

namespace hybridsim::cli {

HelpFormatter::HelpFormatter() { column_width(30); }

std::string HelpFormatter::make_option_opts(const CLI::Option* opt) const {
  if (!opt->get_option_text().empty()) return " " + opt->get_option_text();
  if (opt->get_type_size() == 0) return "";
  // CLI11 appends each validator's description to the type ("INT:POSITIVE"): the range is
  // the description's business, the value's name is the word before the first ':'.
  std::string type = opt->get_type_name();
  type = type.substr(0, type.find(':'));
  if (type == "INT" || type == "UINT") type = "N";
  return type.empty() ? "" : " " + type;
}

std::string HelpFormatter::make_option_desc(const CLI::Option* opt) const {
  std::string desc = opt->get_description();
  // get_needs()/get_excludes() return their sets by value: each is taken once.
  const auto names = [](const std::set<CLI::Option*>& opts) {
    std::string out;
    for (const CLI::Option* o : opts) out += (out.empty() ? "" : ", ") + o->get_name();
    return out;
  };
  if (const auto needs = opt->get_needs(); !needs.empty()) desc += " (needs " + names(needs) + ")";
  if (const auto excludes = opt->get_excludes(); !excludes.empty())
    desc += " (not with " + names(excludes) + ")";
  return desc;
}

}  // namespace hybridsim::cli
