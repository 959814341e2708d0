#pragma once
// Measured against predicted: the theory (exact), the paper's series and quoted numbers,
// as the JSON `measured` and `theory` blocks and as a short table for people.
#include <cstdio>
#include <optional>

#include <nlohmann/json.hpp>

#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/theory/theory.hpp"

namespace hybridsim::cli {

/// Prints the prediction, and the measurement when given.
void print_analysis(std::FILE* out, const LoopSpec& spec, const TheoryResult& t, const Measurement* m);

}  // namespace hybridsim::cli
