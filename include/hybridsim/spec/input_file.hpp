#pragma once
// Reading a whole user input file (table, loop file, recording) into memory, refusing what
// would never end or never fit: directories, FIFOs, devices, files over a size cap.
#include <cstdint>
#include <string>

namespace hybridsim {

/// The size caps of each kind of input (docs/robustness.md). A recording's events carry
/// 32-bit lengths that LCM's decoders take as int, so a log may not exceed 2 GiB - 1.
struct InputCaps {
  static constexpr std::uint64_t kTable = std::uint64_t{64} << 20;           // 64 MiB
  static constexpr std::uint64_t kLoopFile = std::uint64_t{16} << 20;        // 16 MiB
  static constexpr std::uint64_t kRecording = (std::uint64_t{1} << 31) - 1;  // 2 GiB - 1
};

/// The bytes of the regular file `path`. `what` names the kind of file in messages
/// ("table file"). Throws InputError "PATH: problem" when it is missing, not a regular file
/// (a directory, FIFO, device), larger than `cap` bytes, or cannot be read.
std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t cap);

}  // namespace hybridsim
