#include "empty_value.hpp"

#include <string>

#include <CLI/CLI.hpp>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

namespace {

std::string spelling(const CLI::Option& o) {
  if (!o.get_lnames().empty()) return "--" + o.get_lnames().front();
  if (!o.get_snames().empty()) return "-" + o.get_snames().front();
  return o.get_name(true);  // a positional: its name, e.g. LOG
}

}  // namespace

void refuse_empty_values(const CLI::App& app) {
  for (const CLI::Option* o : app.get_options()) {
    if (o->count() == 0 || o->get_items_expected_max() == 0) continue;  // not given, or a switch
    for (const std::string& v : o->results())
      if (v.empty())
        throw InputError(spelling(*o) + ": empty value " +
                         (o->get_lnames().empty() && o->get_snames().empty()
                              ? std::string("(give the file)")
                              : "(give a value, or leave " + spelling(*o) + " out for its default)"));
  }
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) refuse_empty_values(*s);
}

}  // namespace hybridsim::cli
