#pragma once
// The value names help shows after a flag, in place of CLI11's TEXT: what the flag takes.
namespace hybridsim::cli {

inline constexpr const char* kDuration = "DURATION";    ///< number with unit: 1.6ms, 100us, 2s
inline constexpr const char* kFrequency = "FREQUENCY";  ///< number with unit: 1Hz, 6.28rad/s
inline constexpr const char* kFile = "FILE";
inline constexpr const char* kNumber = "NUMBER";

}  // namespace hybridsim::cli
