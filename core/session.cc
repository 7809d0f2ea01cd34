// Implementation pending (issue 2).
#include "core/session.h"
