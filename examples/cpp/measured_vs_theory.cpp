// hybridsim as a library: run a loop, measure its damping and frequency from the run's
// own samples, and set that against the Z-transform theory of the same loop, through the
// pipeline the command line's `run` uses (docs/library.md): prepare() -> LoopRun -> judge().
//
//   measured_vs_theory [LOOP_FILE [FRAME_S]]
//
// Case 1 is the built-in loop (the paper's: 1 Hz, zeta 0.2) at T = 1.6 ms with rate
// updating; case 2, when given, is a loop file (docs/loop-file.md) with its own settings
// (its "timing", "update", "adc", ... sections, as `hybridsim run --loop` applies them:
// updating only if the file turns it on), at FRAME_S seconds when given (it overrides the
// file's timing.frame), else at the file's frame, else 0.01 s. Prints, for each case, the
// loop, the measured and the theory's freq_ratio and zeta_hat and the stability margin.
// Exit 0 when both cases have a damped mode to compare, 1 when one has none (or the run
// failed or diverged), 2 for bad input. Build: examples/cpp/CMakeLists.txt (find_package).
// One include, the umbrella header (include/hybridsim/hybridsim.hpp).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <hybridsim/hybridsim.hpp>  // the whole library: LoopSpec, Emulator, measure, analyse, ...

namespace {

// Prepares `spec` (a loop with equations: trimmed and linearised), runs it on the virtual
// clock recording the measured channel (channel 0: x for the built-in loop), judges the run
// and prints measured against theory. Returns false when either has no damped mode to
// compare.
bool compare(const char* name, const hybridsim::LoopSpec& spec) {
  const hybridsim::PreparedLoop prepared = hybridsim::prepare(spec);  // operating point, theory, mode
  hybridsim::LoopRun run(prepared);
  const hybridsim::RunStats stats = run.run(nullptr);  // every frame, virtual clock, no other sink
  const hybridsim::RunVerdict verdict = run.judge(stats);
  const hybridsim::Measurement& measured = verdict.measured;
  const hybridsim::TheoryResult& theory = prepared.theory;
  const hybridsim::LoopSpec& ran = run.emulator().spec();

  std::printf("case %s: a = %.12g rad/s, zeta = %.12g, T = %.12g s, updating %s, %lld frames\n", name,
              theory.a, theory.zeta, ran.frame(), ran.update.enabled ? "on" : "off",
              static_cast<long long>(stats.frames));
  if (!verdict.ok() || !measured.ok || !measured.oscillatory || !theory.oscillatory) {
    const std::string why = !verdict.diverged.empty() ? verdict.diverged
                            : !stats.error.empty()    ? stats.error
                                                      : measured.message;
    std::printf("  no damped mode to compare: %s\n", why.c_str());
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
    // The built-in loop (a = 2 pi rad/s, zeta = 0.2) with settings as the flags give them:
    // T = 1.6 ms, updating v + h v' (h = T/2 + DAC delay = 1.5 T). apply_settings checks
    // them and names the origin of a bad one.
    hybridsim::LoopSpec builtin = hybridsim::make_builtin_loop({});
    hybridsim::LoopSettings builtin_settings;
    builtin_settings.frame_s.set(1.6e-3, "case builtin: frame");
    builtin_settings.update.set(true, "case builtin: update");
    hybridsim::apply_settings(builtin, builtin_settings);
    ok = compare("builtin", builtin) && ok;

    if (argc >= 2) {
      // The loop file with its own settings applied; `file_settings` receives them, so that
      // FRAME_S can override the file's frame and the rest be applied again with it.
      hybridsim::LoopSettings file_settings;
      hybridsim::LoopSpec file = hybridsim::read_loop_file(argv[1], &file_settings);
      hybridsim::LoopSettings mine;
      if (argc == 3) {
        char* end = nullptr;
        const double frame = std::strtod(argv[2], &end);
        if (end == argv[2] || *end != '\0' || !(frame > 0)) {
          std::fprintf(stderr, "%s: FRAME_S: '%s' is not a positive number of seconds\n", argv[0], argv[2]);
          return 2;
        }
        mine.frame_s.set(frame, "FRAME_S");
      } else if (!file_settings.frame_s) {
        mine.frame_s.set(0.01, "FRAME_S (default 0.01)");
      }
      if (!mine.empty()) hybridsim::apply_settings(file, file_settings.overridden_by(mine));
      ok = compare(argv[1], file) && ok;
    }
    return ok ? 0 : 1;
  } catch (const hybridsim::InputError& e) {  // a bad loop file or setting
    std::fprintf(stderr, "%s: error: %s\n", argv[0], e.what());
    return 2;
  } catch (const std::exception& e) {  // RunError: a theory the loop's values defeat
    std::fprintf(stderr, "%s: error: %s\n", argv[0], e.what());
    return 1;
  }
}
