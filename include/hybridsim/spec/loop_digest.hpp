#pragma once
// A fingerprint of the loop that two processes of one hybrid loop (the plant and the
// digital computer, docs/hil.md) compare before they run: both must hold the same
// patch, channels, tables, timing, updating and converters, or the split loop is not
// the loop either side thinks it runs.
#include <cstdint>
#include <string>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// FNV-1a (64 bit) over a canonical serialisation of what both sides of a split loop
/// use: the state names, A, B, E, the channels (names, rows), the functions (table name,
/// axes, breakpoints, values, extrapolation, inputs), the timing (T, DAC delay), the
/// updating and the ADC/DAC settings. Doubles enter by their bits (so 0.1 and 0.1 + 1 ulp
/// differ); the loop's name, its forcing, its initial state, the run's duration and the
/// integrator do not enter (they are the plant's own business: the digital side runs
/// until the plant ends the run). The built-in loop's table range follows its initial
/// state and forcing (builtin_loop.cpp), so for it those still reach the digest.
std::uint64_t loop_digest(const LoopSpec& spec);

/// loop_digest as 16 lowercase hex digits.
std::string loop_digest_hex(const LoopSpec& spec);

}  // namespace hybridsim
