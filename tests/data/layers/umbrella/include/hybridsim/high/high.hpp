#pragma once
#include "hybridsim/run_t.hpp"
