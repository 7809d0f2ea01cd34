// Implementation pending (issue 2).
#include "core/calibration_io.h"
