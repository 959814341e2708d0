#pragma once
// The umbrella header may include the library layers (low, high: accepted), not the cli
// layer nor the LCM types (rejected by tools/check-layers).
#include "hybridsim/low/low.hpp"
#include "hybridsim/high/high.hpp"
#include "hybridsim/cli/cli.hpp"
#include "hybridsim/run_t.hpp"
