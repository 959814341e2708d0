#pragma once
// An empty value ("--loop ''", "--frame=") is a mistake, not "not given": a script whose
// variable came out empty must not run the built-in loop or write nothing, silently.

namespace CLI {
class App;
}

namespace hybridsim::cli {

/// Throws InputError "FLAG: empty value ..." for the first option of `app` or any of its
/// subcommands that was given an empty value (options not given have no values). Also
/// after a failed parse: CLI11 keeps what it read, and an empty value is the better reason
/// than its "Could not convert".
void refuse_empty_values(const CLI::App& app);

}  // namespace hybridsim::cli
