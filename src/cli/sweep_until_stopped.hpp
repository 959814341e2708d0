#pragma once
// `hybridsim sweep` stopped by a signal keeps what it computed (issue 26, item 9): the
// sweep's points computed by the analysis layer's own sweep_point, on as many threads as
// run_sweep uses, with a stop flag that run_sweep has not.
#include <atomic>
#include <cstddef>
#include <vector>

#include "hybridsim/analysis/sweep.hpp"

namespace hybridsim::cli {

/// The points of a sweep that were computed.
struct PartialSweep {
  std::vector<SweepPoint> points;  ///< in run_sweep's order, those not computed left out
  std::size_t total = 0;           ///< the points of the whole sweep
  bool stopped = false;            ///< `stop` was set before every point was computed
};

/// run_sweep's points; once `stop` (may be null) is set no point is started, the ones
/// under way finish (one point is one sweep_point). An error of a point is rethrown as
/// run_sweep does.
PartialSweep run_sweep_until(const SweepOptions& o, const std::atomic<bool>* stop);

}  // namespace hybridsim::cli
