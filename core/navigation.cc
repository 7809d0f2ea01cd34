// Implementation pending (issue 2).
#include "core/navigation.h"
