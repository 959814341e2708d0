#include "hybridsim/telemetry/report.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "hybridsim/realtime/timing_stats.hpp"

namespace hybridsim {

namespace {
nlohmann::json or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
}  // namespace

nlohmann::json config_json(const LoopSpec& s) {
  nlohmann::json c;
  c["loop"] = s.name;
  c["frame_s"] = s.frame();
  c["duration_s"] = s.timing.duration_s;
  c["frames"] = s.frames();
  c["a"] = or_null(s.a);
  c["zeta"] = or_null(s.zeta);
  c["aT"] = or_null(s.a * s.frame());
  c["update"] = s.update.enabled;
  c["horizon_s"] = s.horizon();
  c["derivative"] = s.update.enabled ? nlohmann::json(to_string(s.update.derivative)) : nlohmann::json();
  c["tf_s"] = s.update.tf_s;
  c["sample_hold"] = s.adc.sample_hold;
  c["conversion_time_s"] = s.adc.conversion_time_s;
  c["dac_delay_s"] = s.dac_delay();
  c["adc_bits"] = s.adc.bits;
  c["adc_range"] = s.adc.range;
  c["dac_bits"] = s.dac.bits;
  c["dac_range"] = s.dac.range;
  c["noise"] = s.adc.noise_rms;
  c["seed"] = s.adc.seed;
  c["input"] = to_string(s.input.kind);
  c["amplitude"] = s.input.amplitude;
  c["input_freq_rad_s"] =
      s.input.kind == InputSpec::Kind::Sine ? nlohmann::json(s.input.freq_rad_s) : nlohmann::json();
  c["integrator"] = to_string(s.solver.integrator);
  c["solver"] = to_string(s.solver.method);
  c["rtol"] = s.solver.effective_rtol();
  c["atol"] = s.solver.effective_atol();
  c["clock"] = clock_name(Clock::Virtual);
  nlohmann::json states = nlohmann::json::array(), channels = nlohmann::json::array(),
                 functions = nlohmann::json::array();
  for (const auto& st : s.patch.states) states.push_back({{"name", st.name}, {"initial", st.initial}});
  for (const auto& ch : s.channels) channels.push_back(ch.name);
  for (const auto& f : s.functions) {
    nlohmann::json inputs = nlohmann::json::array();
    for (auto k : f.inputs) inputs.push_back(s.channels[k].name);
    functions.push_back({{"name", f.table.name()},
                         {"inputs", inputs},
                         {"extrapolation", to_string(f.table.extrapolation())}});
  }
  c["states"] = states;
  c["channels"] = channels;
  c["functions"] = functions;
  return c;
}

nlohmann::json run_json(const RunStats& r) {
  return {{"frames", r.frames},
          {"completed", r.completed},
          {"error", r.error.empty() ? nlohmann::json() : nlohmann::json(r.error)},
          {"wall_s", r.wall_s},
          {"frames_per_s", r.frames_per_s},
          {"cvode_steps", r.integrator.steps},
          {"rhs_evals", r.integrator.rhs_evals},
          {"restarts", r.integrator.restarts},
          {"adc_saturations", r.adc_saturations},
          {"dac_saturations", r.dac_saturations},
          {"table_out_of_range", r.table_out_of_range}};
}

nlohmann::json summary_json(const LoopSpec& spec, const RunStats& stats) {
  nlohmann::json j;
  j["config"] = config_json(spec);
  j["run"] = run_json(stats);
  j["measured"] = nullptr;
  j["theory"] = nullptr;
  j["config"]["clock"] = clock_name(stats.clock);
  j["timing"] = stats.timing ? timing_json(*stats.timing) : nlohmann::json();
  j["lcm"] = nullptr;
  return j;
}

}  // namespace hybridsim
