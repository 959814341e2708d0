// A lower layer reaching up: tools/check-layers must reject it.
#include "hybridsim/high/high.hpp"
