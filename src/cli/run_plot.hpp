#pragma once
// `run --plot FILE`: the run's response against the ideal continuous loop and the theory's
// envelope, through tools/plot-run.
#include <string>

#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/theory/theory.hpp"
#include "plotting.hpp"

namespace hybridsim::cli {

/// Checks FILE before the run (see check_plotting): exit 2 for a bad or unwritable path,
/// 1 when tools/plot-run or matplotlib is missing.
Plotter check_run_plot(const std::string& file);

/// Draws the run: the measured channel's samples (`response`, deviations from `offset`),
/// the ideal continuous loop (T -> 0: the same loop emulated at a frame a power of two
/// smaller, without updating or converter effects), the envelope +-C e^{sigma^ t} of the
/// theory's principal root (an unforced run only), and the error against the ideal.
void write_run_plot(const Plotter& p, const LoopSpec& spec, const TheoryResult& theory,
                    const ResponseRecorder& response, double offset, const Measurement& measured);

}  // namespace hybridsim::cli
