// hybridsim as a library: run a loop, measure its damping and frequency from the run's
// own samples, and set that against the Z-transform theory of the same loop.
//
//   measured_vs_theory [LOOP_FILE [FRAME_S]]
//
// Case 1 is the built-in loop (the paper's: 1 Hz, zeta 0.2) at T = 1.6 ms with rate
// updating; case 2, when given, is a loop file (docs/loop-file.md) at FRAME_S seconds
// (default 0.01) without updating. Build: examples/cpp/CMakeLists.txt (find_package).
// One include, the umbrella header (include/hybridsim/hybridsim.hpp).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <hybridsim/hybridsim.hpp>  // the whole library: LoopSpec, Emulator, measure, analyse, ...

namespace {

// Runs `spec` frame by frame, recording channel 0 (x), and prints measured and theory.
// Returns false when either has no damped mode to compare.
bool compare(const char* name, const hybridsim::LoopSpec& spec) {
  const hybridsim::TheoryResult theory = hybridsim::analyse(spec);
  hybridsim::Emulator emulator(spec);
  hybridsim::ResponseRecorder response(emulator.spec());  // a FrameSink: gets every frame
  const hybridsim::RunStats stats = emulator.run(&response);
  const hybridsim::Measurement measured = hybridsim::measure(response, spec.frame(), theory.a, theory.zeta);

  std::printf("case %s: a = %.12g rad/s, zeta = %.12g, T = %.12g s, updating %s, %lld frames\n", name,
              theory.a, theory.zeta, spec.frame(), spec.update.enabled ? "on" : "off",
              static_cast<long long>(stats.frames));
  if (!stats.completed || !measured.ok || !measured.oscillatory || !theory.oscillatory) {
    std::printf("  no damped mode to compare: %s%s\n", stats.error.c_str(), measured.message.c_str());
    return false;
  }
  std::printf("                  freq_ratio        zeta_hat\n");
  std::printf("  measured    %.12f  %.12f\n", measured.figures.freq_ratio, measured.figures.zeta_hat);
  std::printf("  theory      %.12f  %.12f\n", theory.figures.freq_ratio, theory.figures.zeta_hat);
  std::printf("  difference  %14.3e  %14.3e   (fit resolution %.1e, %.1e)\n",
              measured.figures.freq_ratio - theory.figures.freq_ratio,
              measured.figures.zeta_hat - theory.figures.zeta_hat, measured.freq_ratio_uncertainty,
              measured.zeta_hat_uncertainty);
  std::printf("  stability margin max|z| = %.9f (%s)\n", theory.max_abs_root,
              hybridsim::stability_verdict(theory));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 3) {
    std::fprintf(stderr, "usage: %s [LOOP_FILE [FRAME_S]]\n", argv[0]);
    return 2;
  }
  try {
    bool ok = true;
    hybridsim::LoopSpec builtin = hybridsim::make_builtin_loop({});  // a = 2 pi rad/s, zeta = 0.2
    builtin.timing.frame_s = 1.6e-3;
    builtin.update.enabled = true;  // v + h v', h = T/2 + DAC delay = 1.5 T
    ok = compare("builtin", builtin) && ok;

    if (argc >= 2) {
      hybridsim::LoopSpec file;
      hybridsim::load_loop_file(argv[1], file);
      char* end = nullptr;
      file.timing.frame_s = argc == 3 ? std::strtod(argv[2], &end) : 0.01;
      if (argc == 3 && (end == argv[2] || *end != '\0' || !(file.timing.frame_s > 0))) {
        std::fprintf(stderr, "%s: FRAME_S: '%s' is not a positive number of seconds\n", argv[0], argv[2]);
        return 2;
      }
      ok = compare(argv[1], file) && ok;
    }
    return ok ? 0 : 1;
  } catch (const hybridsim::InputError& e) {  // a bad loop file or setting
    std::fprintf(stderr, "%s: error: %s\n", argv[0], e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", argv[0], e.what());
    return 1;
  }
}
