#pragma once
// Which clock paces a run. An enum in every core type; text ("virtual", "realtime") only
// at the edges: the summary JSON, the LCM run message, the --clock flag.
#include <optional>
#include <string_view>

namespace hybridsim {

/// Virtual: frames as fast as possible, deterministic. Realtime: frames at the wall-clock
/// rate (realtime_runner.hpp), timing measured.
enum class Clock { Virtual, Realtime };

/// "virtual" or "realtime".
constexpr const char* clock_name(Clock c) { return c == Clock::Realtime ? "realtime" : "virtual"; }

/// The clock named `name` (clock_name's text); nullopt for any other text.
constexpr std::optional<Clock> parse_clock(std::string_view name) {
  if (name == "realtime") return Clock::Realtime;
  if (name == "virtual") return Clock::Virtual;
  return std::nullopt;
}

}  // namespace hybridsim
