#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "hybridsim/csv_writer.hpp"
#include "hybridsim/emulator.hpp"
#include "hybridsim/errors.hpp"
#include "hybridsim/report.hpp"

namespace hybridsim::cli {

namespace {

void write_json(const std::string& path, const nlohmann::json& j) {
  if (path == "-") {
    std::cout << j.dump(2) << '\n';
    return;
  }
  std::ofstream f(path);
  if (!f) throw InputError("--json: " + path + ": cannot open for writing");
  f << j.dump(2) << '\n';
  if (!f) throw RunError("--json: " + path + ": write failed");
}

void print_summary(std::FILE* out, const LoopSpec& s, const RunStats& r, const Emulator& em) {
  std::fprintf(out, "hybridsim: loop %s", s.name.c_str());
  if (std::isfinite(s.a)) std::fprintf(out, ", a = %.6g rad/s (%.6g Hz), zeta = %.6g", s.a, s.a / (2 * M_PI), s.zeta);
  std::fprintf(out, "\n  frame T = %.6g s", s.frame());
  if (std::isfinite(s.a)) std::fprintf(out, " (aT = %.6g, %.1f frames/radian)", s.a * s.frame(), 1 / (s.a * s.frame()));
  std::fprintf(out, ", DAC delay %.6g s, %s\n", s.dac_delay(), s.adc.sample_hold ? "sample-hold" : "no sample-hold (skewed)");
  if (s.update.enabled)
    std::fprintf(out, "  rate updating: %s derivative, h = %.6g s\n", to_string(s.update.derivative), s.horizon());
  else
    std::fprintf(out, "  rate updating: off\n");
  std::fprintf(out, "  integrator %s", to_string(s.solver.integrator));
  if (s.solver.integrator == SolverSpec::Integrator::Cvode)
    std::fprintf(out, " (%s, rtol %.3g, atol %.3g): %llu steps, %llu rhs evaluations, %llu restarts",
                 to_string(s.solver.method), s.solver.effective_rtol(), s.solver.effective_atol(),
                 static_cast<unsigned long long>(r.integrator.steps), static_cast<unsigned long long>(r.integrator.rhs_evals),
                 static_cast<unsigned long long>(r.integrator.restarts));
  std::fprintf(out, "\n  %lld frames in %.3f s wall (%.4g frames/s)\n", static_cast<long long>(r.frames), r.wall_s, r.frames_per_s);
  const double* x = nullptr;
  (void)x;
  (void)em;
  if (r.adc_saturations || r.dac_saturations || r.table_out_of_range)
    std::fprintf(out, "  warning: %llu ADC saturations, %llu DAC saturations, %llu table inputs out of range\n",
                 static_cast<unsigned long long>(r.adc_saturations), static_cast<unsigned long long>(r.dac_saturations),
                 static_cast<unsigned long long>(r.table_out_of_range));
  if (!r.completed) std::fprintf(out, "  stopped early: %s\n", r.error.c_str());
}

}  // namespace

int run_command(const RunOptions& o) {
  if (o.clock != "virtual")
    throw InputError("--clock: '" + o.clock + "' is not available (only virtual: deterministic, as fast as possible)");
  if (o.csv == "-" && o.json == "-") throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  Emulator em(make_spec(o.loop));
  std::unique_ptr<CsvFrameWriter> csv;
  if (!o.csv.empty()) csv = std::make_unique<CsvFrameWriter>(o.csv, em);
  const RunStats r = em.run(csv.get());
  if (csv) csv->close();
  const auto summary = summary_json(em.spec(), r);
  if (!o.json.empty()) write_json(o.json, summary);
  if (!o.quiet) print_summary(o.json == "-" || o.csv == "-" ? stderr : stdout, em.spec(), r, em);
  if (!r.completed) {
    std::fprintf(stderr, "hybridsim: error: %s\n", r.error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace hybridsim::cli
