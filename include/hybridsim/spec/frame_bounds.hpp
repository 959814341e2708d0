#pragma once
// Bounds on the frame that validate() and the commands share.

namespace hybridsim {

/// The largest aT accepted for a loop with a single a (the built-in loop): a frame of more
/// than ~1600 cycles of the loop is no sampled-data loop, and the frame map's entries
/// (powers of aT) lose their precision from about aT 1e6 on.
inline constexpr double kMaxAT = 1e4;

}  // namespace hybridsim
