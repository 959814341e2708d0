// libFuzzer target: the loop-file reader, then the validation every run does. Table files
// named by a loop resolve against docs/examples (the seed loops' tables). Only an
// InputError may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/loop_spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    hybridsim::LoopSpec spec;
    hybridsim::loop_from_text(text, "fuzz.json", HYBRIDSIM_FUZZ_BASE_DIR, spec);
    hybridsim::validate(spec);
  } catch (const hybridsim::InputError&) {
  }
  return 0;
}
