#pragma once
// The run summary: stable JSON keys in SI units, and its short human-readable form.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/emulator/emulator.hpp"

namespace hybridsim {

/// Every setting of a loop: frame_s, a, zeta, update, horizon_s, derivative, tf_s,
/// sample_hold, conversion_time_s, dac_delay_s, integrator, solver, rtol, atol, ...
nlohmann::json config_json(const LoopSpec& spec);

/// {"frames", "completed", "error", "wall_s", "frames_per_s", "cvode_steps", "rhs_evals",
///  "restarts", "adc_saturations", "dac_saturations", "table_out_of_range"}.
nlohmann::json run_json(const RunStats& stats);

/// The summary document: config (config.clock from stats.clock), run, timing (real-time
/// runs: timing_json of stats.timing, else null), and null placeholders measured, theory,
/// lcm for the parts other modules fill.
nlohmann::json summary_json(const LoopSpec& spec, const RunStats& stats);

}  // namespace hybridsim
