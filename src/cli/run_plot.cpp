#include "run_plot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

namespace {

// The ideal run's frame is T / k: k a power of two, 8..64, so that the ideal run has at
// most ~2e6 frames. Its own error from sampling is k times below the run's (O(aT)).
constexpr std::int64_t kMaxIdealFrames = 2'000'000;

struct Ideal {
  std::vector<double> samples;
  double dt = 0;  // between samples
  int factor = 0;
  std::string error;  // why it is missing
};

Ideal ideal_response(const LoopSpec& spec, std::size_t channel, double offset, double duration_s) {
  Ideal out;
  LoopSpec fine = spec;
  // As long as the run was (a run stopped early, or --duration inf, is not spec's duration).
  fine.timing.duration_s = duration_s;
  int k = 64;
  while (k > 8 && static_cast<std::int64_t>(duration_s / spec.frame()) * k > kMaxIdealFrames) k /= 2;
  fine.timing.frame_s = spec.frame() / k;
  fine.timing.dac_delay_s = std::numeric_limits<double>::quiet_NaN();  // the next (fine) frame clock
  fine.update.enabled = false;
  fine.adc.bits = 0;
  fine.adc.noise_rms = 0;
  fine.adc.sample_hold = true;
  fine.adc.conversion_time_s = 0;
  fine.dac.bits = 0;
  // A linear patch: the matrix exponential is exact and ~100x faster than CVODE.
  if (!fine.patch.equations) fine.solver.integrator = SolverSpec::Integrator::Exact;
  try {
    Emulator em(fine);
    ResponseRecorder rec(em.spec(), channel);
    rec.set_offset(offset);
    const RunStats r = em.run(&rec);
    if (!r.completed) out.error = r.error;
    out.samples = rec.samples();
    out.dt = fine.frame() * static_cast<double>(rec.stride());
    out.factor = k;
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

}  // namespace

Plotter check_run_plot(const std::string& file) {
  return check_plotting(file, "--plot", "plot-run", "HYBRIDSIM_PLOT_RUN");
}

void write_run_plot(const Plotter& p, const LoopSpec& spec, const TheoryResult& theory,
                    const ResponseRecorder& response, double offset, const Measurement& measured) {
  const double run_s = static_cast<double>(response.samples().size() * response.stride()) * spec.frame();
  const Ideal ideal = ideal_response(spec, response.channel(), offset, std::max(run_s, spec.frame()));
  const bool have_root = theory.principal >= 0;
  nlohmann::json d = {
      {"loop", spec.name},
      {"channel", spec.channels.at(response.channel()).name},
      {"input", to_string(spec.input.kind)},
      {"frame_s", spec.frame()},
      {"a", theory.a},
      {"zeta", theory.zeta},
      {"update", spec.update.enabled ? to_string(spec.update.derivative) : "off"},
      {"dt", spec.frame() * static_cast<double>(response.stride())},
      {"samples", response.samples()},
      {"ideal",
       {{"dt", ideal.dt}, {"samples", ideal.samples}, {"factor", ideal.factor}, {"error", ideal.error}}},
      {"theory",
       {{"sigma", have_root ? nlohmann::json(theory.roots[theory.principal].sigma) : nlohmann::json()},
        {"omega", have_root ? nlohmann::json(theory.roots[theory.principal].omega) : nlohmann::json()},
        {"freq_ratio", theory.figures.freq_ratio},
        {"zeta_hat", theory.figures.zeta_hat},
        {"stable", theory.stable}}},
      {"measured",
       {{"ok", measured.ok},
        {"freq_ratio", measured.ok && measured.oscillatory ? nlohmann::json(measured.figures.freq_ratio)
                                                           : nlohmann::json()},
        {"zeta_hat", measured.ok ? nlohmann::json(measured.figures.zeta_hat) : nlohmann::json()}}},
  };
  char tmpl[] = "/tmp/hybridsim-run-plot-XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) throw RunError("--plot: cannot create a temporary data file");
  close(fd);
  const std::string data = tmpl;
  {
    std::ofstream f(data);
    f << d.dump();
    if (!f) {
      std::remove(data.c_str());
      throw RunError("--plot: cannot write the temporary data file " + data);
    }
  }
  try {
    make_plot(p, {data}, "--plot");
  } catch (...) {
    std::remove(data.c_str());
    throw;
  }
  std::remove(data.c_str());
}

}  // namespace hybridsim::cli
