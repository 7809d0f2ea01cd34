// The simulator's ParallelFor is core's (core/parallel.h); this header keeps sim's spelling.
#pragma once

#include "core/parallel.h"

namespace stereocal::sim {
using ::stereocal::ParallelFor;
}  // namespace stereocal::sim
