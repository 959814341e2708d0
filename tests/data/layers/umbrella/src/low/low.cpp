// A layer including the umbrella header: tools/check-layers must reject it.
#include "hybridsim/hybridsim.hpp"
