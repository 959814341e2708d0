#pragma once
// Bounds on the frame that validate() and the commands share.
#include <cstdint>

namespace hybridsim {

/// The largest aT accepted for a loop with a single a (the built-in loop): a frame of more
/// than ~1600 cycles of the loop is no sampled-data loop, and the frame map's entries
/// (powers of aT) lose their precision from about aT 1e6 on.
inline constexpr double kMaxAT = 1e4;

/// The smallest aT accepted for a loop with a single a: below it the frame map's principal
/// root is 1 - O(aT) in double precision and even its long double refinement cannot give
/// the figures to 1e-10 (checked against a 60-digit reference down to 1e-7; at aT 6e-16 the
/// pair came out split with zeta_hat 1.49). A frame that short is the continuous loop.
inline constexpr double kMinAT = 1e-7;
/// Why a frame under kMinAT is refused, for every message that refuses one.
inline constexpr const char* kMinATWhy =
    "a frame that short is the continuous loop; the theory cannot resolve its roots there";

/// The most frames a run may have (a count that fits every counter with room to spare).
inline constexpr std::int64_t kMaxFrames = std::int64_t{1} << 40;

}  // namespace hybridsim
