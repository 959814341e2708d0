#pragma once
// The options of `hybridsim plant` and `hybridsim digital`: the two processes of a loop
// split over LCM (docs/hil.md).
#include <string>

#include <CLI/CLI.hpp>

#include "hybridsim/realtime/plant_runner.hpp"
#include "loop_options.hpp"
#include "realtime_options.hpp"

namespace hybridsim::cli {

/// The link flags both sides share.
struct HilLinkOptions {
  std::string url;                    ///< --lcm: the LCM URL ("" = LCM's default)
  std::string channel = "HYBRIDSIM";  ///< --channel: the prefix of _ADC, _DAC, _HIL
  std::string connect_timeout = "60s";
};

/// Options of `hybridsim plant`.
struct PlantCommandOptions {
  LoopOptions loop;
  Clock clock = Clock::Realtime;
  RealtimeCliOptions rt;
  HilLinkOptions link;
  PlantOptions::DacApply dac_apply = PlantOptions::DacApply::Frame;
  std::string link_timeout = "0.5s";
  std::string csv, json;
  bool quiet = false;
};

/// Options of `hybridsim digital`.
struct DigitalCommandOptions {
  LoopOptions loop;
  HilLinkOptions link;
  std::string link_timeout = "2s";
  bool quiet = false;
};

/// Registers `hybridsim plant`; returns the subcommand.
CLI::App* add_plant_command(CLI::App& app, PlantCommandOptions& o);
/// Registers `hybridsim digital`; returns the subcommand.
CLI::App* add_digital_command(CLI::App& app, DigitalCommandOptions& o);

/// `hybridsim plant`.
int plant_command(const PlantCommandOptions& o);
/// `hybridsim digital`.
int digital_command(const DigitalCommandOptions& o);

}  // namespace hybridsim::cli
