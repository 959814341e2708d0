// libFuzzer target: the table JSON reader, from the file's text (the JSON parser's errors
// included). Only a table or an InputError may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)hybridsim::table_from_text(text, "fuzz.json");
  } catch (const hybridsim::InputError&) {
  }
  return 0;
}
