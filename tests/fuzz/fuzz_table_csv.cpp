// libFuzzer target: the table CSV reader. Any text gets a table or an InputError naming
// the file and line; anything else (another exception, a crash, a sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)hybridsim::table_from_text(text, "fuzz.csv");
  } catch (const hybridsim::InputError&) {
  }
  return 0;
}
