#pragma once
// The LCM flags of `hybridsim run` and the options of `hybridsim analyze LOG`.
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hybridsim/telemetry/lcm_publisher.hpp"

namespace hybridsim::cli {

/// The largest --lcm-batch: frames per message (docs/robustness.md).
inline constexpr int kMaxLcmBatch = 10000;

/// Raw values of --lcm-url, --no-lcm, --lcm-channel, --publish-every, --lcm-batch, --lcm-queue.
struct LcmOptions {
  std::string url;
  bool url_given = false;
  bool no_lcm = false;
  std::string channel = "HYBRIDSIM";
  int publish_every = 1;
  int batch = 0;  ///< 0..kMaxLcmBatch
  std::size_t queue = 16384;
};

/// Registers the LCM flags on `app` (group "LCM telemetry").
void add_lcm_options(CLI::App& app, LcmOptions& o);

/// Whether a run publishes: never with --no-lcm; always with --lcm-url; otherwise only in
/// real-time runs (--clock realtime), on LCM's default URL.
bool lcm_enabled(const LcmOptions& o, Clock clock);

/// The publisher settings of a run (virtual runs wait for the publisher instead of dropping
/// frames, so that a log is complete; real-time runs never block on LCM).
LcmSettings make_lcm_settings(const LcmOptions& o, Clock clock);

/// One line about what was published, from LcmPublisher::lcm_json().
void print_lcm_summary(std::FILE* out, const nlohmann::json& lcm);

/// Options of `hybridsim analyze`.
struct AnalyzeOptions {
  std::string log;
  std::string channel = "HYBRIDSIM";
  std::string json, csv;
  bool quiet = false;
};

/// Registers `hybridsim analyze` on `app`; returns the subcommand.
CLI::App* add_analyze_command(CLI::App& app, AnalyzeOptions& o);

/// `hybridsim analyze LOG`.
int analyze_command(const AnalyzeOptions& o);

}  // namespace hybridsim::cli
